#include "server/merge/ring_key_index.hpp"

#include <nanoflann.hpp>

namespace muitare::server::merge {

namespace {
struct KeyStore {
  int dim = 0;
  std::vector<float> flat;  // size() x dim
  size_t kdtree_get_point_count() const { return dim > 0 ? flat.size() / static_cast<size_t>(dim) : 0; }
  float kdtree_get_pt(size_t i, size_t d) const { return flat[i * static_cast<size_t>(dim) + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexDynamicAdaptor<nanoflann::L2_Simple_Adaptor<float, KeyStore>, KeyStore, -1,
                                                        size_t>;
}  // namespace

struct RingKeyIndex::Impl {
  KeyStore store;
  Tree tree;
  explicit Impl(int dim) : store{dim, {}}, tree(dim, store, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {}
};

RingKeyIndex::RingKeyIndex(int dimension) : impl_(std::make_unique<Impl>(dimension > 0 ? dimension : 1)) {}
RingKeyIndex::~RingKeyIndex() = default;
RingKeyIndex::RingKeyIndex(RingKeyIndex&&) noexcept = default;
RingKeyIndex& RingKeyIndex::operator=(RingKeyIndex&&) noexcept = default;

bool RingKeyIndex::add(const std::vector<float>& key) {
  if (static_cast<int>(key.size()) != impl_->store.dim) return false;
  const size_t index = size();
  impl_->store.flat.insert(impl_->store.flat.end(), key.begin(), key.end());
  impl_->tree.addPoints(index, index);
  return true;
}

std::vector<std::pair<size_t, float>> RingKeyIndex::nearest(const std::vector<float>& key, size_t k) const {
  std::vector<std::pair<size_t, float>> out;
  if (static_cast<int>(key.size()) != impl_->store.dim || size() == 0 || k == 0) return out;
  k = std::min(k, size());
  std::vector<size_t> idx(k);
  std::vector<float> d2(k);
  nanoflann::KNNResultSet<float, size_t> result(k);
  result.init(idx.data(), d2.data());
  impl_->tree.findNeighbors(result, key.data(), nanoflann::SearchParams());
  for (size_t i = 0; i < result.size(); ++i) out.emplace_back(idx[i], d2[i]);
  return out;
}

size_t RingKeyIndex::size() const { return impl_->store.kdtree_get_point_count(); }

}  // namespace muitare::server::merge
