#include "solid_fea/packing/packing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <unordered_map>

namespace lbfea::solid::packing {

double uniform01(std::uint64_t bits) {
  return double(bits >> 11) * 0x1.0p-53;
}

Shape make_shape(std::string name, const Eigen::Matrix3Xd& nodes, Triangles triangles) {
  Shape s;
  s.name = std::move(name);
  s.nodes = nodes;
  s.triangles = std::move(triangles);
  std::vector<Vec3> v(std::size_t(nodes.cols()));
  for (long i = 0; i < nodes.cols(); ++i) v[std::size_t(i)] = nodes.col(i);
  s.hull = VertexSet(v);
  double vol = 0.0;  // divergence theorem over the outward triangles
  for (const auto& t : s.triangles)
    vol += Vec3(nodes.col(t[0])).dot(Vec3(nodes.col(t[1])).cross(Vec3(nodes.col(t[2])))) / 6.0;
  s.volume = vol;
  return s;
}

Eigen::Matrix3Xd placed_nodes(const Shape& s, const Placement& p) {
  const Mat3 R = p.orientation.toRotationMatrix();
  return (R * s.nodes).colwise() + p.centre;
}

namespace {

using clock_type = std::chrono::steady_clock;
constexpr double kMargin = 1e-9;  // certified gaps keep this to spare (round-off of the poses)
constexpr double kLead = 0.003;   // how far a particle may grow ahead of the smallest (grow())
constexpr double kRate = 0.0003;  // most growth of a particle's scale in one sweep (grow())

/// A random unit quaternion, uniform on S^3 (so its rotation is uniform on SO(3)): a point drawn
/// uniformly from the cube [-1, 1]^4, kept when inside the unit ball, projected to the sphere.
Eigen::Quaterniond random_orientation(std::mt19937_64& g) {
  for (;;) {
    double q[4], n2 = 0.0;
    for (double& c : q) {
      c = 2.0 * uniform01(g()) - 1.0;
      n2 += c * c;
    }
    if (n2 > 1.0 || n2 < 1e-4) continue;
    const double n = std::sqrt(n2);
    return Eigen::Quaterniond(q[0] / n, q[1] / n, q[2] / n, q[3] / n);
  }
}

/// A small random rotation of angle about up to 2 * step: (1, step * u) normalised, u uniform in
/// the unit ball.
Eigen::Quaterniond small_rotation(std::mt19937_64& g, double step) {
  for (;;) {
    double u[3], n2 = 0.0;
    for (double& c : u) {
      c = 2.0 * uniform01(g()) - 1.0;
      n2 += c * c;
    }
    if (n2 > 1.0) continue;
    const double w = 1.0, x = step * u[0], y = step * u[1], z = step * u[2];
    const double n = std::sqrt(w * w + x * x + y * y + z * z);
    return Eigen::Quaterniond(w / n, x / n, y / n, z / n);
  }
}

Eigen::Quaterniond normalised(const Eigen::Quaterniond& q) {
  const double n = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  return Eigen::Quaterniond(q.w() / n, q.x() / n, q.y() / n, q.z() / n);
}

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

struct Body {
  int shape = 0;
  bool fixed = false;
  double scale = 1.0;  ///< of a population particle while it grows
  Vec3 centre = Vec3::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Mat3 R = Mat3::Identity();
  /// Support at scale 1 along +e_a and -e_a, body rotated: extent of the hull about its centre.
  std::array<double, 3> up{0, 0, 0}, down{0, 0, 0};
};

class Packer {
 public:
  explicit Packer(const Problem& p) : p_(p), gap_(p.min_gap + kMargin) {
    r_max_ = 0.0;
    for (const Shape& s : p_.shapes) r_max_ = std::max(r_max_, s.hull.radius());
    for (int a = 0; a < 3; ++a) {
      const double L = p_.box.size[std::size_t(a)];
      reach_ = 2.0 * r_max_ + gap_;
      nc_[a] = std::max(1, int(std::floor(L / reach_)));
      images_[a] = p_.box.periodic[std::size_t(a)] ? int(std::ceil(reach_ / L)) : 0;
    }
    cells_.resize(std::size_t(nc_[0] * nc_[1] * nc_[2]));
  }

  Result run();

 private:
  // Geometry of bodies.
  void set_pose(Body& b, const Vec3& c, const Eigen::Quaterniond& q) const;
  double scale_of(const Body& b) const { return b.fixed ? 1.0 : b.scale; }
  PlacedHull hull(const Body& b, double scale, const Vec3& shift) const {
    return {&p_.shapes[std::size_t(b.shape)].hull, b.centre + shift, b.R, scale};
  }
  bool walls_ok(const Body& b, double s) const;
  /// Calls f(j, shift) for every body j != i (and its periodic images) whose bounding sphere at
  /// full size reaches that of a body of `shape` at centre c (`shape` is the trial's: body i itself
  /// may not be inserted yet, and then has no shape of its own).
  template <class F>
  void for_neighbours(long i, int shape, const Vec3& c, F&& f) const;
  bool clear(long i, const Body& trial);
  Vec3& axis_of(long i, long j, const Vec3& shift, bool& flipped);
  std::uint64_t key(long i, long j, const Vec3& shift) const;
  // Cells.
  int cell_of(const Vec3& c) const;
  void insert(long i);
  void erase(long i);
  // Steps.
  bool insert_all(double scale, long attempt);
  void sweep();
  /// Grows each particle in turn to what its neighbours and the walls certify; true when all are
  /// at full size.
  bool grow();
  double volume_reached() const;

  const Problem& p_;
  const double gap_;
  double r_max_ = 0.0, reach_ = 0.0;
  int nc_[3] = {1, 1, 1}, images_[3] = {0, 0, 0};
  std::vector<Body> bodies_;
  std::vector<int> cell_;  // per body
  std::vector<std::vector<long>> cells_;
  std::unordered_map<std::uint64_t, Vec3> axes_;
  double start_scale_ = 0.5;
  double step_t_ = 1.0, step_r_ = 0.1;
  long tried_ = 0, kept_ = 0;
  std::mt19937_64 mc_;
};

void Packer::set_pose(Body& b, const Vec3& c, const Eigen::Quaterniond& q) const {
  Vec3 w = c;
  for (int a = 0; a < 3; ++a)
    if (p_.box.periodic[std::size_t(a)]) {
      const double L = p_.box.size[std::size_t(a)];
      while (w[a] < 0.0) w[a] += L;
      while (w[a] >= L) w[a] -= L;
    }
  b.centre = w;
  b.q = q;
  b.R = q.toRotationMatrix();
  const VertexSet& h = p_.shapes[std::size_t(b.shape)].hull;
  for (int a = 0; a < 3; ++a) {
    const Vec3 e = b.R.row(a).transpose();  // R^T e_a
    b.up[std::size_t(a)] = h.support(e);
    b.down[std::size_t(a)] = h.support(-e);
  }
}

bool Packer::walls_ok(const Body& b, double s) const {
  for (int a = 0; a < 3; ++a) {
    const std::size_t k = std::size_t(a);
    const double L = p_.box.size[k];
    if (p_.box.periodic[k]) {
      if (s * (b.up[k] + b.down[k]) + gap_ > L) return false;  // its own image
    } else {
      const double clr = p_.box.wall_clearance + kMargin;
      if (b.centre[a] - s * b.down[k] < clr || b.centre[a] + s * b.up[k] > L - clr) return false;
    }
  }
  return true;
}

int Packer::cell_of(const Vec3& c) const {
  int idx[3];
  for (int a = 0; a < 3; ++a) {
    const double L = p_.box.size[std::size_t(a)];
    idx[a] = std::clamp(int(std::floor(c[a] / L * nc_[a])), 0, nc_[a] - 1);
  }
  return (idx[2] * nc_[1] + idx[1]) * nc_[0] + idx[0];
}

void Packer::insert(long i) {
  cell_[std::size_t(i)] = cell_of(bodies_[std::size_t(i)].centre);
  cells_[std::size_t(cell_[std::size_t(i)])].push_back(i);
}

void Packer::erase(long i) {
  auto& v = cells_[std::size_t(cell_[std::size_t(i)])];
  v.erase(std::find(v.begin(), v.end(), i));
}

template <class F>
void Packer::for_neighbours(long i, int shape, const Vec3& c, F&& f) const {
  int lo[3], hi[3], home[3];
  {
    const int h = cell_of(c);
    home[0] = h % nc_[0];
    home[1] = (h / nc_[0]) % nc_[1];
    home[2] = h / (nc_[0] * nc_[1]);
  }
  for (int a = 0; a < 3; ++a) {
    if (nc_[a] <= 3) {
      lo[a] = 0;
      hi[a] = nc_[a] - 1;
    } else if (p_.box.periodic[std::size_t(a)]) {
      lo[a] = home[a] - 1;
      hi[a] = home[a] + 1;
    } else {
      lo[a] = std::max(0, home[a] - 1);
      hi[a] = std::min(nc_[a] - 1, home[a] + 1);
    }
  }
  const double r_i = p_.shapes[std::size_t(shape)].hull.radius();
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const int cx = (x + nc_[0]) % nc_[0], cy = (y + nc_[1]) % nc_[1],
                  cz = (z + nc_[2]) % nc_[2];
        for (long j : cells_[std::size_t((cz * nc_[1] + cy) * nc_[0] + cx)]) {
          if (j == i) continue;
          const Body& b = bodies_[std::size_t(j)];
          const double r = r_i + p_.shapes[std::size_t(b.shape)].hull.radius() + gap_;
          const Vec3 d0 = b.centre - c;
          // Every image of j within reach (several when the box is small).
          for (int kz = -images_[2]; kz <= images_[2]; ++kz)
            for (int ky = -images_[1]; ky <= images_[1]; ++ky)
              for (int kx = -images_[0]; kx <= images_[0]; ++kx) {
                const Vec3 shift(kx * p_.box.size[0], ky * p_.box.size[1], kz * p_.box.size[2]);
                const Vec3 d = d0 + shift;
                if (d.dot(d) < r * r) f(j, shift);
              }
        }
      }
}

std::uint64_t Packer::key(long i, long j, const Vec3& shift) const {
  std::uint64_t code = 0;
  for (int a = 0; a < 3; ++a) {
    const double L = p_.box.size[std::size_t(a)];
    code = code * 16 + std::uint64_t(std::lround(shift[a] / L) + 8);
  }
  return ((std::uint64_t(i) * std::uint64_t(bodies_.size()) + std::uint64_t(j)) << 12) | code;
}

/// The cached axis of pair (i, j + shift), stored from the lower index to the higher; zero (no
/// axis yet: the line of centres is tried) for a new pair. Explicitly zero: Eigen's default
/// constructor leaves a vector uninitialised, and a start axis from garbage would make the packing
/// depend on the heap.
Vec3& Packer::axis_of(long i, long j, const Vec3& shift, bool& flipped) {
  flipped = i > j;
  const std::uint64_t k = flipped ? key(j, i, -shift) : key(i, j, shift);
  return axes_.try_emplace(k, Vec3::Zero()).first->second;
}

bool Packer::clear(long i, const Body& trial) {
  if (!walls_ok(trial, scale_of(trial))) return false;
  bool ok = true;
  for_neighbours(i, trial.shape, trial.centre, [&](long j, const Vec3& shift) {
    if (!ok) return;
    const Body& b = bodies_[std::size_t(j)];
    if (b.shape < 0) return;  // not inserted yet
    bool flipped = false;
    Vec3& axis = axis_of(i, j, shift, flipped);
    const PlacedHull hi = hull(trial, scale_of(trial), Vec3::Zero()),
                     hj = hull(b, scale_of(b), shift);
    Vec3 n = flipped ? Vec3(-axis) : axis;
    ok = separated(hi, hj, gap_, n);
    if (ok) axis = flipped ? Vec3(-n) : n;
  });
  return ok;
}

bool Packer::insert_all(double scale, long attempt) {
  start_scale_ = scale;
  bodies_.clear();
  axes_.clear();
  for (auto& c : cells_) c.clear();
  for (const Placement& f : p_.fixed) {
    Body b;
    b.shape = f.shape;
    b.fixed = true;
    set_pose(b, f.centre, normalised(f.orientation));
    bodies_.push_back(b);
  }
  const long n_fixed = long(bodies_.size());
  for (const Population& pop : p_.populations)
    for (long k = 0; k < pop.count; ++k) {
      Body b;
      b.shape = -1 - pop.shape;  // not inserted yet: neighbours skip it
      bodies_.push_back(b);
    }
  cell_.assign(bodies_.size(), 0);
  for (long i = 0; i < n_fixed; ++i) insert(i);
  long i = n_fixed;
  for (const Population& pop : p_.populations) {
    std::mt19937_64 g(attempt == 0 ? pop.seed
                                   : splitmix(pop.seed ^ splitmix(std::uint64_t(attempt))));
    for (long k = 0; k < pop.count; ++k, ++i) {
      Body trial;
      trial.shape = pop.shape;
      trial.scale = scale;
      bool placed = false;
      for (int attempt = 0; attempt < 2000 && !placed; ++attempt) {
        Vec3 c;
        for (int a = 0; a < 3; ++a) c[a] = uniform01(g()) * p_.box.size[std::size_t(a)];
        set_pose(trial, c, random_orientation(g));
        placed = clear(i, trial);
      }
      if (!placed) return false;
      bodies_[std::size_t(i)] = trial;
      insert(i);
    }
  }
  return true;
}

void Packer::sweep() {
  long tried = 0, kept = 0;
  for (long i = 0; i < long(bodies_.size()); ++i) {
    const Body& b = bodies_[std::size_t(i)];
    if (b.fixed) continue;
    Body trial = b;
    if (uniform01(mc_()) < 0.5) {
      Vec3 d;
      for (int a = 0; a < 3; ++a) d[a] = step_t_ * (2.0 * uniform01(mc_()) - 1.0);
      set_pose(trial, b.centre + d, b.q);
    } else {
      set_pose(trial, b.centre, normalised(small_rotation(mc_, step_r_) * b.q));
    }
    ++tried;
    if (!clear(i, trial)) continue;
    ++kept;
    erase(i);
    bodies_[std::size_t(i)] = trial;
    insert(i);
  }
  tried_ += tried;
  kept_ += kept;
  const double rate = tried ? double(kept) / double(tried) : 0.0;
  const double f = rate > 0.4 ? 1.1 : 0.9;
  step_t_ = std::clamp(step_t_ * f, 1e-4, 0.25 * r_max_);
  step_r_ = std::clamp(step_r_ * f, 1e-4, 0.5);
}

/// Each particle grows to the scale its constraints certify at their current state (see the
/// header): Gauss-Seidel over the particles, so each sees its neighbours' new scales.
bool Packer::grow() {
  bool all = true;
  // No particle runs ahead of the smallest by more than kLead: a few large ones would cage the
  // small ones between them, and the packing would jam (tried: it does, at 40 % red cells).
  double smallest = 1.0;
  for (const Body& b : bodies_)
    if (!b.fixed) smallest = std::min(smallest, b.scale);
  const double cap = std::min(1.0, smallest + kLead);
  for (long i = 0; i < long(bodies_.size()); ++i) {
    Body& a = bodies_[std::size_t(i)];
    if (a.fixed || a.scale >= 1.0) continue;
    double s_max = cap;
    for (int k = 0; k < 3; ++k) {
      const std::size_t kk = std::size_t(k);
      const double L = p_.box.size[kk];
      if (p_.box.periodic[kk]) {
        s_max = std::min(s_max, (L - gap_) / (a.up[kk] + a.down[kk]));
      } else {
        const double clr = p_.box.wall_clearance + kMargin;
        s_max = std::min(s_max, (a.centre[k] - clr) / a.down[kk]);
        s_max = std::min(s_max, (L - clr - a.centre[k]) / a.up[kk]);
      }
    }
    for_neighbours(i, a.shape, a.centre, [&](long j, const Vec3& shift) {
      const Body& b = bodies_[std::size_t(j)];
      bool flipped = false;
      Vec3& axis = axis_of(i, j, shift, flipped);
      Vec3 n = flipped ? Vec3(-axis) : axis;
      const VertexSet &ha = p_.shapes[std::size_t(a.shape)].hull,
                      &hb = p_.shapes[std::size_t(b.shape)].hull;
      auto bound = [&](const Vec3& u) {
        const double sa = ha.support(a.R.transpose() * u), sb = hb.support(-(b.R.transpose() * u));
        return (u.dot(b.centre + shift - a.centre) - gap_ - scale_of(b) * sb) / sa;
      };
      // The cached axis first; GJK's best axis only where that one limits the growth.
      double s_pair = bound(n);
      if (s_pair < s_max) {
        hull_distance(hull(a, a.scale, Vec3::Zero()), hull(b, scale_of(b), shift), n);
        s_pair = std::max(s_pair, bound(n));
        axis = flipped ? Vec3(-n) : n;
      }
      s_max = std::min(s_max, s_pair);
    });
    // Half way to what is certified, at most kRate a sweep: slow growth leaves the moves time to
    // rearrange the particles (fast growth jams them early, as in Lubachevsky-Stillinger).
    double target = a.scale;
    if (s_max >= cap)
      target = cap;
    else if (s_max > a.scale)
      target = a.scale + 0.5 * (s_max - a.scale);
    a.scale = std::min(target, a.scale + kRate);
    if (a.scale >= 1.0 && s_max >= 1.0)
      a.scale = 1.0;
    else
      all = false;
  }
  return all;
}

double Packer::volume_reached() const {
  double v = 0.0;
  for (const Body& b : bodies_)
    if (!b.fixed) v += b.scale * b.scale * b.scale * p_.shapes[std::size_t(b.shape)].volume;
  return v;
}

Result Packer::run() {
  const auto t0 = clock_type::now();
  Result r;
  std::uint64_t seed = 0x5EEDull;
  for (const Population& pop : p_.populations) seed = splitmix(seed ^ pop.seed);
  mc_.seed(seed);
  double s0 = 0.5;
  long attempt = 0;
  while (!insert_all(s0, 0)) {
    s0 *= 0.7;
    if (s0 < 0.01) {
      r.why = "could not insert the particles even at 1 % of their size";
      r.seconds = std::chrono::duration<double>(clock_type::now() - t0).count();
      return r;
    }
  }
  auto smallest = [&] {
    double m = 1.0;
    for (const Body& b : bodies_)
      if (!b.fixed) m = std::min(m, b.scale);
    return m;
  };
  double best = smallest();
  long best_at = 0;
  long sweep_no = 0;
  for (; sweep_no < p_.max_sweeps; ++sweep_no) {
    if (grow()) {
      r.done = true;
      break;
    }
    const double m = smallest();
    if (m > best * (1.0 + 1e-4)) {
      best = m;
      best_at = sweep_no;
    } else if (sweep_no - best_at > p_.stall_sweeps) {
      // Jammed: a cage of grown neighbours holds the smallest particle. Start again from a new
      // random insertion (its seeds derived from the populations' and the attempt's number).
      if (++attempt > p_.max_restarts) {
        r.why = "the particles jammed " + std::to_string(attempt) + " times";
        break;
      }
      r.restarts = attempt;
      if (!insert_all(s0, attempt)) break;
      best = smallest();
      best_at = sweep_no;
    }
    sweep();
  }
  if (!r.done && r.why.empty()) r.why = "max_sweeps reached";
  if (!r.done && r.why.empty()) r.why = "the insertion failed";
  r.scale = 1.0;
  double full = 0.0;
  for (const Body& b : bodies_)
    if (!b.fixed) {
      r.scale = std::min(r.scale, b.scale);
      full += p_.shapes[std::size_t(b.shape)].volume;
    }
  r.volume_reached = full > 0.0 ? volume_reached() / full : 1.0;
  r.sweeps = sweep_no;
  r.acceptance = tried_ ? double(kept_) / double(tried_) : 0.0;
  for (const Body& b : bodies_)
    if (!b.fixed) r.particles.push_back({b.shape, b.centre, b.q});
  r.seconds = std::chrono::duration<double>(clock_type::now() - t0).count();
  return r;
}

}  // namespace

Result pack(const Problem& problem) {
  long n = 0;
  for (const Population& p : problem.populations) n += p.count;
  if (n == 0) {
    Result r;
    r.done = true;
    r.scale = r.volume_reached = 1.0;
    return r;
  }
  return Packer(problem).run();
}

Gaps measure_gaps(const Box& box, const std::vector<Shape>& shapes,
                  const std::vector<Placement>& particles, double reach) {
  Gaps g;
  g.surface = g.wall = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Matrix3Xd> x;
  for (const Placement& p : particles) x.push_back(placed_nodes(shapes[std::size_t(p.shape)], p));
  const long n = long(particles.size());
  int images[3];
  for (int a = 0; a < 3; ++a)
    images[a] = box.periodic[std::size_t(a)] ? int(std::ceil(reach / box.size[std::size_t(a)])) : 0;
  for (long i = 0; i < n; ++i) {
    const Shape& si = shapes[std::size_t(particles[std::size_t(i)].shape)];
    for (int a = 0; a < 3; ++a)
      if (!box.periodic[std::size_t(a)]) {
        g.wall = std::min(g.wall, x[std::size_t(i)].row(a).minCoeff());
        g.wall = std::min(g.wall, box.size[std::size_t(a)] - x[std::size_t(i)].row(a).maxCoeff());
      }
    for (long j = i; j < n; ++j) {
      const Shape& sj = shapes[std::size_t(particles[std::size_t(j)].shape)];
      const double r = si.hull.radius() + sj.hull.radius() + reach;
      for (int kz = -images[2]; kz <= images[2]; ++kz)
        for (int ky = -images[1]; ky <= images[1]; ++ky)
          for (int kx = -images[0]; kx <= images[0]; ++kx) {
            if (i == j && kx == 0 && ky == 0 && kz == 0) continue;
            const Vec3 shift(kx * box.size[0], ky * box.size[1], kz * box.size[2]);
            const Vec3 d =
                particles[std::size_t(j)].centre + shift - particles[std::size_t(i)].centre;
            if (d.norm() >= r) continue;
            const Eigen::Matrix3Xd xj = x[std::size_t(j)].colwise() + shift;
            ++g.pairs_measured;
            const double gap = surface_gap(x[std::size_t(i)], si.triangles, xj, sj.triangles,
                                           std::min(g.surface, reach));
            if (gap < g.surface) {
              g.surface = gap;
              g.pair_a = i;
              g.pair_b = j;
            }
            if (inside_surface(xj, sj.triangles, particles[std::size_t(i)].centre) ||
                inside_surface(x[std::size_t(i)], si.triangles,
                               particles[std::size_t(j)].centre + shift))
              g.nested = true;
          }
    }
  }
  return g;
}

}  // namespace lbfea::solid::packing
