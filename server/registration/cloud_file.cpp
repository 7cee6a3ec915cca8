#include "server/registration/cloud_file.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace muitare::server::registration {

namespace {

constexpr size_t kMaxPoints = 100'000'000;  // refuse absurd headers before allocating

enum class Scalar { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64, kBad };

Scalar ply_scalar(const std::string& t) {
  if (t == "char" || t == "int8") return Scalar::kInt8;
  if (t == "uchar" || t == "uint8") return Scalar::kUint8;
  if (t == "short" || t == "int16") return Scalar::kInt16;
  if (t == "ushort" || t == "uint16") return Scalar::kUint16;
  if (t == "int" || t == "int32") return Scalar::kInt32;
  if (t == "uint" || t == "uint32") return Scalar::kUint32;
  if (t == "float" || t == "float32") return Scalar::kFloat32;
  if (t == "double" || t == "float64") return Scalar::kFloat64;
  return Scalar::kBad;
}

size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::kInt8: case Scalar::kUint8: return 1;
    case Scalar::kInt16: case Scalar::kUint16: return 2;
    case Scalar::kInt32: case Scalar::kUint32: case Scalar::kFloat32: return 4;
    case Scalar::kFloat64: return 8;
    case Scalar::kBad: return 0;
  }
  return 0;
}

double read_scalar(const char* p, Scalar s, bool big_endian) {
  unsigned char b[8];
  const size_t n = scalar_size(s);
  std::memcpy(b, p, n);
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(b, b + n);
  switch (s) {
    case Scalar::kInt8: { int8_t v; std::memcpy(&v, b, 1); return v; }
    case Scalar::kUint8: { uint8_t v; std::memcpy(&v, b, 1); return v; }
    case Scalar::kInt16: { int16_t v; std::memcpy(&v, b, 2); return v; }
    case Scalar::kUint16: { uint16_t v; std::memcpy(&v, b, 2); return v; }
    case Scalar::kInt32: { int32_t v; std::memcpy(&v, b, 4); return v; }
    case Scalar::kUint32: { uint32_t v; std::memcpy(&v, b, 4); return v; }
    case Scalar::kFloat32: { float v; std::memcpy(&v, b, 4); return v; }
    case Scalar::kFloat64: { double v; std::memcpy(&v, b, 8); return v; }
    case Scalar::kBad: return 0;
  }
  return 0;
}

// Splits the header (up to and including the end line) from the body.
bool split_header(std::string_view bytes, std::string_view end_token, std::vector<std::string>* lines, size_t* body) {
  size_t pos = 0;
  while (pos < bytes.size()) {
    size_t eol = bytes.find('\n', pos);
    if (eol == std::string_view::npos) return false;
    std::string line(bytes.substr(pos, eol - pos));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = eol + 1;
    lines->push_back(line);
    if (line.rfind(end_token, 0) == 0) {
      *body = pos;
      return true;
    }
    if (lines->size() > 10000) return false;
  }
  return false;
}

bool parse_count(const std::string& s, size_t* out) {
  if (s.empty() || s.size() > 12) return false;
  size_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<size_t>(c - '0');
  }
  *out = v;
  return true;
}

}  // namespace

CloudParse parse_ply(std::string_view bytes) {
  CloudParse r;
  std::vector<std::string> lines;
  size_t body = 0;
  if (bytes.substr(0, 3) != "ply") return {{}, "not a PLY file (no 'ply' magic)"};
  if (!split_header(bytes, "end_header", &lines, &body)) return {{}, "PLY header truncated (no end_header)"};
  enum class Format { kAscii, kLittle, kBig, kNone } format = Format::kNone;
  size_t vertex_count = 0;
  bool in_vertex = false, seen_vertex = false, element_before_vertex = false;
  std::vector<Scalar> props;
  int ix = -1, iy = -1, iz = -1;
  for (size_t li = 1; li < lines.size(); ++li) {
    std::istringstream ss(lines[li]);
    std::string kw;
    ss >> kw;
    if (kw == "format") {
      std::string f;
      ss >> f;
      if (f == "ascii") format = Format::kAscii;
      else if (f == "binary_little_endian") format = Format::kLittle;
      else if (f == "binary_big_endian") format = Format::kBig;
      else return {{}, "PLY: unknown format '" + f + "'"};
    } else if (kw == "element") {
      std::string name, count;
      ss >> name >> count;
      if (seen_vertex) {
        in_vertex = false;
        continue;  // elements after the vertices are never read
      }
      if (name == "vertex") {
        if (!parse_count(count, &vertex_count) || vertex_count > kMaxPoints) return {{}, "PLY: bad vertex count"};
        in_vertex = seen_vertex = true;
      } else {
        size_t n = 0;
        if (parse_count(count, &n) && n > 0) element_before_vertex = true;
      }
    } else if (kw == "property" && in_vertex) {
      std::string type, name;
      ss >> type;
      if (type == "list") return {{}, "PLY: list property in vertex element not supported"};
      ss >> name;
      const Scalar s = ply_scalar(type);
      if (s == Scalar::kBad) return {{}, "PLY: unknown property type '" + type + "'"};
      if (name == "x") ix = static_cast<int>(props.size());
      if (name == "y") iy = static_cast<int>(props.size());
      if (name == "z") iz = static_cast<int>(props.size());
      props.push_back(s);
    }
  }
  if (format == Format::kNone) return {{}, "PLY: no format line"};
  if (!seen_vertex) return {{}, "PLY: no vertex element"};
  if (element_before_vertex) return {{}, "PLY: elements before the vertices are not supported"};
  if (ix < 0 || iy < 0 || iz < 0) return {{}, "PLY: vertex element lacks x, y or z"};
  r.points.reserve(std::min(vertex_count, bytes.size()));
  if (format == Format::kAscii) {
    std::istringstream ss{std::string(bytes.substr(body))};
    std::vector<double> v(props.size());
    for (size_t i = 0; i < vertex_count; ++i) {
      for (auto& x : v) {
        if (!(ss >> x)) return {{}, "PLY: ascii body truncated at vertex " + std::to_string(i)};
      }
      r.points.emplace_back(static_cast<float>(v[static_cast<size_t>(ix)]), static_cast<float>(v[static_cast<size_t>(iy)]),
                            static_cast<float>(v[static_cast<size_t>(iz)]));
    }
    return r;
  }
  std::vector<size_t> offset(props.size());
  size_t stride = 0;
  for (size_t k = 0; k < props.size(); ++k) {
    offset[k] = stride;
    stride += scalar_size(props[k]);
  }
  if (stride == 0) return {{}, "PLY: empty vertex record"};
  if ((bytes.size() - body) / stride < vertex_count) return {{}, "PLY: binary body truncated"};
  const bool big = format == Format::kBig;
  for (size_t i = 0; i < vertex_count; ++i) {
    const char* rec = bytes.data() + body + i * stride;
    auto get = [&](int k) {
      return static_cast<float>(read_scalar(rec + offset[static_cast<size_t>(k)], props[static_cast<size_t>(k)], big));
    };
    r.points.emplace_back(get(ix), get(iy), get(iz));
  }
  return r;
}

CloudParse parse_pcd(std::string_view bytes) {
  std::vector<std::string> lines;
  size_t body = 0;
  if (!split_header(bytes, "DATA", &lines, &body)) return {{}, "not a PCD file or header truncated (no DATA line)"};
  std::vector<std::string> fields;
  std::vector<size_t> sizes, counts;
  std::vector<char> types;
  size_t points = 0;
  bool have_points = false;
  std::string data;
  for (const auto& line : lines) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string kw, tok;
    ss >> kw;
    if (kw == "FIELDS") {
      while (ss >> tok) fields.push_back(tok);
    } else if (kw == "SIZE") {
      while (ss >> tok) {
        size_t v = 0;
        if (!parse_count(tok, &v)) return {{}, "PCD: bad SIZE"};
        sizes.push_back(v);
      }
    } else if (kw == "TYPE") {
      while (ss >> tok) types.push_back(tok.empty() ? '?' : tok[0]);
    } else if (kw == "COUNT") {
      while (ss >> tok) {
        size_t v = 0;
        if (!parse_count(tok, &v) || v == 0 || v > 1024) return {{}, "PCD: bad COUNT"};
        counts.push_back(v);
      }
    } else if (kw == "POINTS") {
      ss >> tok;
      if (!parse_count(tok, &points) || points > kMaxPoints) return {{}, "PCD: bad POINTS"};
      have_points = true;
    } else if (kw == "DATA") {
      ss >> data;
    }
  }
  if (fields.empty() || !have_points) return {{}, "not a PCD file (no FIELDS / POINTS)"};
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size()) {
    return {{}, "PCD: FIELDS, SIZE, TYPE and COUNT disagree"};
  }
  std::vector<Scalar> scalars;
  for (size_t k = 0; k < fields.size(); ++k) {
    Scalar s = Scalar::kBad;
    const char t = types[k];
    const size_t z = sizes[k];
    if (t == 'F' && z == 4) s = Scalar::kFloat32;
    if (t == 'F' && z == 8) s = Scalar::kFloat64;
    if (t == 'I' && z == 1) s = Scalar::kInt8;
    if (t == 'I' && z == 2) s = Scalar::kInt16;
    if (t == 'I' && z == 4) s = Scalar::kInt32;
    if (t == 'U' && z == 1) s = Scalar::kUint8;
    if (t == 'U' && z == 2) s = Scalar::kUint16;
    if (t == 'U' && z == 4) s = Scalar::kUint32;
    if (s == Scalar::kBad) return {{}, "PCD: unsupported field type/size for '" + fields[k] + "'"};
    scalars.push_back(s);
  }
  int ix = -1, iy = -1, iz = -1;
  std::vector<size_t> offset(fields.size()), value_index(fields.size());
  size_t stride = 0, values = 0;
  for (size_t k = 0; k < fields.size(); ++k) {
    if (fields[k] == "x") ix = static_cast<int>(k);
    if (fields[k] == "y") iy = static_cast<int>(k);
    if (fields[k] == "z") iz = static_cast<int>(k);
    offset[k] = stride;
    value_index[k] = values;
    stride += sizes[k] * counts[k];
    values += counts[k];
  }
  if (ix < 0 || iy < 0 || iz < 0) return {{}, "PCD: no x, y, z fields"};
  CloudParse r;
  r.points.reserve(std::min(points, bytes.size()));
  if (data == "ascii") {
    std::istringstream ss{std::string(bytes.substr(body))};
    std::vector<double> v(values);
    for (size_t i = 0; i < points; ++i) {
      for (auto& x : v) {
        std::string tok;
        if (!(ss >> tok)) return {{}, "PCD: ascii body truncated at point " + std::to_string(i)};
        x = std::strtod(tok.c_str(), nullptr);  // "nan" allowed (PCL writes it for invalid points)
      }
      r.points.emplace_back(static_cast<float>(v[value_index[static_cast<size_t>(ix)]]),
                            static_cast<float>(v[value_index[static_cast<size_t>(iy)]]),
                            static_cast<float>(v[value_index[static_cast<size_t>(iz)]]));
    }
    return r;
  }
  if (data != "binary") return {{}, "PCD: DATA '" + data + "' not supported (ascii or binary)"};
  if (stride == 0 || (bytes.size() - body) / stride < points) return {{}, "PCD: binary body truncated"};
  for (size_t i = 0; i < points; ++i) {
    const char* rec = bytes.data() + body + i * stride;
    auto get = [&](int k) {
      return static_cast<float>(read_scalar(rec + offset[static_cast<size_t>(k)], scalars[static_cast<size_t>(k)], false));
    };
    r.points.emplace_back(get(ix), get(iy), get(iz));
  }
  return r;
}

CloudParse parse_cloud(std::string_view bytes) {
  if (bytes.substr(0, 3) == "ply") return parse_ply(bytes);
  // PCD headers start with comments or VERSION / FIELDS.
  const size_t first = bytes.find_first_not_of(" \t\r\n");
  if (first != std::string_view::npos &&
      (bytes.substr(first, 1) == "#" || bytes.substr(first, 7) == "VERSION" || bytes.substr(first, 6) == "FIELDS")) {
    return parse_pcd(bytes);
  }
  return {{}, "neither PLY nor PCD"};
}

CloudParse read_cloud_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {{}, "cannot open '" + path + "'"};
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string bytes = ss.str();
  CloudParse r = parse_cloud(bytes);
  if (!r.ok()) r.error = path + ": " + r.error;
  return r;
}

std::string write_ply_xyz(const std::string& path, const std::vector<Eigen::Vector3f>& points) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return "cannot create '" + path + "'";
  out << "ply\nformat binary_little_endian 1.0\nelement vertex " << points.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (const auto& p : points) {
    float v[3] = {p.x(), p.y(), p.z()};
    if constexpr (std::endian::native == std::endian::big) {
      for (auto& f : v) {
        auto b = std::bit_cast<uint32_t>(f);
        b = __builtin_bswap32(b);
        f = std::bit_cast<float>(b);
      }
    }
    out.write(reinterpret_cast<const char*>(v), sizeof v);
  }
  return out ? "" : "write failed for '" + path + "'";
}

}  // namespace muitare::server::registration
