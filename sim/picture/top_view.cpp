#include "sim/picture/top_view.hpp"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace muitare::sim {
static_assert(sizeof(Rgb) == 3, "rows are written straight from the pixel array");

Rgb robot_colour(int robot) {
  static const Rgb kColours[8] = {{230, 25, 75}, {0, 130, 200}, {255, 160, 0}, {145, 30, 180},
                                  {70, 200, 60}, {240, 50, 230}, {0, 128, 128}, {170, 110, 40}};
  return kColours[((robot % 8) + 8) % 8];
}

TopViewImage::TopViewImage(const World& world, const RayCaster& caster, double mpp) {
  const Eigen::Vector3d size = world.bounds.size();
  mpp_ = mpp > 0 ? mpp : std::max(size.x(), size.y()) / 1000.0;
  x0_ = world.bounds.min.x();
  y1_ = world.bounds.max.y();
  width_ = std::max(1, static_cast<int>(std::ceil(size.x() / mpp_)));
  height_ = std::max(1, static_cast<int>(std::ceil(size.y() / mpp_)));
  pixels_.assign(static_cast<size_t>(width_) * height_, Rgb{20, 20, 30});
  const float top = static_cast<float>(world.bounds.max.z() + 1.0);
  const float depth = static_cast<float>(size.z() + 2.0);
  const double zlo = world.bounds.min.z(), zspan = std::max(1.0, size.z());
  const Eigen::Vector3f light = Eigen::Vector3f(-0.4f, 0.5f, 0.77f).normalized();
  for (int py = 0; py < height_; ++py)
    for (int px = 0; px < width_; ++px) {
      const float x = static_cast<float>(x0_ + (px + 0.5) * mpp_), y = static_cast<float>(y1_ - (py + 0.5) * mpp_);
      const RayHit h = caster.cast({x, y, top}, {0, 0, -1}, 0.0f, depth);
      if (!h.hit) continue;
      const double z = top - h.distance;
      const double shade = 0.35 + 0.65 * std::max(0.0f, h.normal.dot(light));
      const double lift = 0.45 + 0.55 * std::clamp((z - zlo) / zspan, 0.0, 1.0);
      const uint8_t v = static_cast<uint8_t>(std::clamp(255.0 * shade * lift, 0.0, 255.0));
      put(px, py, {v, v, static_cast<uint8_t>(std::min(255, v + 10))});
    }
}

Eigen::Vector2d TopViewImage::to_pixel(const Eigen::Vector2d& xy) const {
  return {(xy.x() - x0_) / mpp_, (y1_ - xy.y()) / mpp_};
}

void TopViewImage::put(int px, int py, Rgb c) {
  if (px < 0 || py < 0 || px >= width_ || py >= height_) return;
  pixels_[static_cast<size_t>(py) * width_ + px] = c;
}

void TopViewImage::draw_free_space(const FreeSpaceGraph& fs) {
  const int largest = fs.main_component();
  for (const auto& c : fs.cells()) {
    if (!c.drivable || c.component != largest) continue;  // the robots' free space only (not roofs)
    const Eigen::Vector3d p = fs.cell_centre(c);
    const double half = fs.config().cell_m / 2;
    const Eigen::Vector2d a = to_pixel({p.x() - half, p.y() + half}), b = to_pixel({p.x() + half, p.y() - half});
    for (int py = static_cast<int>(a.y()); py < static_cast<int>(std::ceil(b.y())); ++py)
      for (int px = static_cast<int>(a.x()); px < static_cast<int>(std::ceil(b.x())); ++px) {
        if (px < 0 || py < 0 || px >= width_ || py >= height_) continue;
        Rgb& q = pixels_[static_cast<size_t>(py) * width_ + px];
        const bool main = c.component == largest;
        const Rgb tint = c.floor == 0 ? Rgb{60, 200, 90} : Rgb{40, static_cast<uint8_t>(120 + 25 * (c.floor % 5)), 210};
        const double a_tint = main ? 0.35 : 0.0;
        q.r = static_cast<uint8_t>(q.r * (1 - a_tint) + tint.r * a_tint);
        q.g = static_cast<uint8_t>(q.g * (1 - a_tint) + tint.g * a_tint);
        q.b = static_cast<uint8_t>(q.b * (1 - a_tint) + tint.b * a_tint);
      }
  }
}

void TopViewImage::draw_path(const std::vector<Eigen::Vector2d>& xy, Rgb colour, int thickness) {
  for (size_t i = 1; i < xy.size(); ++i) {
    const Eigen::Vector2d a = to_pixel(xy[i - 1]), b = to_pixel(xy[i]);
    const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() * 2)));
    for (int k = 0; k <= steps; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / steps);
      for (int dy = -thickness / 2; dy <= thickness / 2; ++dy)
        for (int dx = -thickness / 2; dx <= thickness / 2; ++dx)
          put(static_cast<int>(p.x()) + dx, static_cast<int>(p.y()) + dy, colour);
    }
  }
}

void TopViewImage::draw_marker(const Eigen::Vector2d& xy, Rgb colour, MarkerShape shape, int size) {
  const Eigen::Vector2d c = to_pixel(xy);
  const int cx = static_cast<int>(c.x()), cy = static_cast<int>(c.y());
  for (int dy = -size; dy <= size; ++dy)
    for (int dx = -size; dx <= size; ++dx) {
      bool on = false;
      switch (shape) {
        case MarkerShape::kCircle: {
          const int r2 = dx * dx + dy * dy;
          on = r2 <= size * size && r2 >= (size - 2) * (size - 2);
          break;
        }
        case MarkerShape::kCross: on = std::abs(dx - dy) <= 1 || std::abs(dx + dy) <= 1; break;
        case MarkerShape::kSquare: on = std::abs(dx) >= size - 1 || std::abs(dy) >= size - 1; break;
      }
      if (on) put(cx + dx, cy + dy, colour);
    }
}

void TopViewImage::write_png(const std::string& path) const {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write '" + path + "'");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    throw std::runtime_error("libpng failed writing '" + path + "'");
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, width_, height_, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height_; ++y)
    png_write_row(png, reinterpret_cast<png_const_bytep>(&pixels_[static_cast<size_t>(y) * width_]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace muitare::sim
