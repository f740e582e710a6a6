#include "coupling_protocol/protocol/recording.hpp"

#include <cstdio>
#include <cstring>

#include "coupling_protocol/io/h5.hpp"

namespace lbfea::coupling::protocol {

namespace {

std::vector<std::uint64_t> dims2(std::size_t rows, std::size_t cols) { return {rows, cols}; }

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void check_dims(const io::H5Reader& r, const std::string& file, const std::string& ds,
                const std::vector<std::uint64_t>& want) {
  if (!r.has(ds)) throw InputError(file + ": dataset " + ds + " is missing");
  auto got = r.dims(ds);
  std::uint64_t n_got = 1, n_want = 1;
  for (auto d : got) n_got *= d;
  for (auto d : want) n_want *= d;
  if (n_got != n_want)
    throw InputError(file + ": dataset " + ds + " holds " + std::to_string(n_got) + " values, the scene needs " +
                     std::to_string(n_want));
}

template <class T>
void compare_array(std::span<const T> a, std::span<const T> b, const std::string& file, std::int64_t step,
                   const char* field) {
  if (a.size() != b.size())
    throw PeerFailure("replay differs from " + file + " at step " + std::to_string(step) + ": " + field + " has " +
                      std::to_string(a.size()) + " values, recorded " + std::to_string(b.size()));
  if (std::memcmp(a.data(), b.data(), a.size_bytes()) == 0) return;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(T)) != 0)
      throw PeerFailure("replay differs from " + file + " at step " + std::to_string(step) + ": " + field + "[" +
                        std::to_string(i) + "] = " + num(static_cast<double>(a[i])) + ", recorded " +
                        num(static_cast<double>(b[i])));
}

}  // namespace

std::string step_key(std::int64_t step) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%010lld", static_cast<long long>(step));
  return buf;
}

Recorder::Recorder(const std::filesystem::path& file, const Scene& scene, const std::string& case_toml)
    : h5_(std::make_unique<io::H5File>(file)) {
  std::int64_t version = kProtocolVersion, hash = 0, traffic = static_cast<std::int64_t>(scene.traffic),
               k = scene.substeps;
  std::memcpy(&hash, &scene.scene_hash, sizeof hash);
  h5_->write("meta/protocol_version", &version, {1});
  h5_->write("meta/scene_hash", &hash, {1});
  h5_->write("meta/traffic", &traffic, {1});
  h5_->write("meta/substeps", &k, {1});
  h5_->write("meta/case_toml", reinterpret_cast<const std::uint8_t*>(case_toml.data()), {case_toml.size()});
  std::vector<std::int64_t> table;
  for (const auto& p : scene.particles) table.insert(table.end(), {p.type, p.n_nodes, p.n_triangles, 0});
  h5_->write("scene/particles", table.data(), dims2(scene.particles.size(), 4));
  std::vector<std::int32_t> tris(scene.triangles.begin(), scene.triangles.end());
  h5_->write("scene/triangles", tris.data(), dims2(scene.n_triangles(), 3));
}

Recorder::~Recorder() = default;

void Recorder::surface(const SurfaceView& s) {
  const std::string g = "surface/" + step_key(s.step) + "/";
  h5_->write(g + "frames", reinterpret_cast<const double*>(s.frames.data()), dims2(s.frames.size(), 13));
  h5_->write(g + "x", s.x.data(), dims2(s.x.size() / 3, 3));
  h5_->write(g + "v", s.v.data(), dims2(s.v.size() / 3, 3));
}

void Recorder::tractions(const TractionView& t) {
  const std::string g = "tractions/" + step_key(t.step) + "/";
  if (t.traffic == Traffic::Nodal) {
    h5_->write(g + "nodal", t.nodal.data(), dims2(t.nodal.size() / 3, 3));
    return;
  }
  const std::size_t n = t.links.size();
  std::vector<std::int32_t> particle(n), triangle(n);
  std::vector<double> bary(2 * n), force(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    particle[i] = static_cast<std::int32_t>(t.links[i].particle);
    triangle[i] = static_cast<std::int32_t>(t.links[i].triangle);
    std::memcpy(&bary[2 * i], t.links[i].bary, sizeof(double) * 2);
    std::memcpy(&force[3 * i], t.links[i].force, sizeof(double) * 3);
  }
  h5_->write(g + "link_particle", particle.data(), {n});
  h5_->write(g + "link_triangle", triangle.data(), {n});
  h5_->write(g + "link_bary", bary.data(), dims2(n, 2));
  h5_->write(g + "link_force", force.data(), dims2(n, 3));
}

void Recorder::commit() { h5_->commit(); }

// ---------------------------------------------------------------------------------------------

Recording::Recording(const std::filesystem::path& file)
    : path_(file), h5_(std::make_unique<io::H5Reader>(file)) {
  if (h5_->has("meta/protocol_version")) {
    auto v = h5_->read_int64("meta/protocol_version");
    if (v.size() != 1 || v[0] != kProtocolVersion)
      throw InputError(file.string() + ": recorded with protocol version " + (v.empty() ? "?" : std::to_string(v[0])) +
                       ", this build reads version " + std::to_string(kProtocolVersion));
  }
}
Recording::~Recording() = default;

std::optional<std::uint64_t> Recording::scene_hash() const {
  if (!h5_->has("meta/scene_hash")) return std::nullopt;
  auto v = h5_->read_int64("meta/scene_hash");
  if (v.size() != 1) return std::nullopt;
  std::uint64_t h;
  std::memcpy(&h, &v[0], sizeof h);
  return h;
}

bool Recording::has_scene() const { return h5_->has("scene/particles"); }

Scene Recording::scene(std::size_t max_links) const {
  const std::string file = path_.string();
  if (!has_scene()) throw InputError(file + ": /scene/particles is missing (the fluid needs the particle table)");
  auto table = h5_->read_int64("scene/particles");
  if (table.size() % 4 != 0) throw InputError(file + ": /scene/particles must be an int64 array of shape [P,4]");
  Scene s;
  if (auto h = scene_hash()) s.scene_hash = *h;
  if (h5_->has("meta/traffic")) s.traffic = h5_->read_int64("meta/traffic").at(0) == 2 ? Traffic::Nodal : Traffic::Links;
  if (h5_->has("meta/substeps")) s.substeps = static_cast<std::uint32_t>(h5_->read_int64("meta/substeps").at(0));
  s.max_links = max_links;
  for (std::size_t p = 0; p < table.size() / 4; ++p) {
    if (table[4 * p + 1] < 3 || table[4 * p + 2] < 0 || table[4 * p + 1] > (1 << 24) || table[4 * p + 2] > (1 << 25))
      throw InputError(file + ": /scene/particles row " + std::to_string(p) + " has impossible counts");
    s.add_particle(static_cast<std::uint32_t>(table[4 * p]), static_cast<std::uint32_t>(table[4 * p + 1]),
                   static_cast<std::uint32_t>(table[4 * p + 2]));
  }
  const std::uint64_t n_tri = s.particles.empty() ? 0 : s.particles.back().triangle_offset + s.particles.back().n_triangles;
  check_dims(*h5_, file, "scene/triangles", {n_tri, 3});
  auto tris = h5_->read_int32("scene/triangles");
  for (const auto& p : s.particles)
    for (std::uint64_t t = p.triangle_offset; t < p.triangle_offset + p.n_triangles; ++t)
      for (int c = 0; c < 3; ++c) {
        auto node = tris[3 * t + c];
        if (node < 0 || static_cast<std::uint32_t>(node) >= p.n_nodes)
          throw InputError(file + ": /scene/triangles row " + std::to_string(t) + " names node " +
                           std::to_string(node) + " outside particle " + std::to_string(p.id));
        s.triangles.push_back(static_cast<std::uint32_t>(node));
      }
  return s;
}

bool Recording::has_surface(std::int64_t step) const { return h5_->has("surface/" + step_key(step) + "/x"); }
bool Recording::has_tractions(std::int64_t step) const {
  const std::string g = "tractions/" + step_key(step) + "/";
  return h5_->has(g + "nodal") || h5_->has(g + "link_force");
}

void Recording::surface(std::int64_t step, const Scene& scene, MessageWriter& w) const {
  const std::string file = path_.string(), g = "surface/" + step_key(step) + "/";
  if (!has_surface(step))
    throw InputError(file + ": no surface state for coupling step " + std::to_string(step) + " (" + g + "x)");
  SurfaceSlot slot = layout_surface(w, scene, step, 0, 0);
  check_dims(*h5_, file, g + "x", {scene.n_nodes(), 3});
  check_dims(*h5_, file, g + "v", {scene.n_nodes(), 3});
  auto x = h5_->read_double(g + "x"), v = h5_->read_double(g + "v");
  std::memcpy(slot.x.data(), x.data(), slot.x.size_bytes());
  std::memcpy(slot.v.data(), v.data(), slot.v.size_bytes());
  if (h5_->has(g + "frames")) {
    check_dims(*h5_, file, g + "frames", {scene.particles.size(), 13});
    auto f = h5_->read_double(g + "frames");
    std::memcpy(slot.frames.data(), f.data(), slot.frames.size_bytes());
  } else {
    std::memset(slot.frames.data(), 0, slot.frames.size_bytes());
    for (auto& fr : slot.frames) fr.orientation[0] = 1.0;
  }
}

void Recording::tractions(std::int64_t step, const Scene& scene, MessageWriter& w) const {
  const std::string file = path_.string(), g = "tractions/" + step_key(step) + "/";
  if (!has_tractions(step))
    throw InputError(file + ": no tractions for coupling step " + std::to_string(step) + " (" + g + ")");
  TractionSlot slot = layout_tractions(w, scene, step, 0, 0);
  if (scene.traffic == Traffic::Nodal) {
    check_dims(*h5_, file, g + "nodal", {scene.n_nodes(), 3});
    auto f = h5_->read_double(g + "nodal");
    std::memcpy(slot.nodal().data(), f.data(), slot.nodal().size_bytes());
  } else {
    if (!h5_->has(g + "link_force"))
      throw InputError(file + ": " + g + " holds nodal forces but the scene's traffic is links");
    auto particle = h5_->read_int32(g + "link_particle");
    const std::size_t n = particle.size();
    check_dims(*h5_, file, g + "link_triangle", {n});
    check_dims(*h5_, file, g + "link_bary", {n, 2});
    check_dims(*h5_, file, g + "link_force", {n, 3});
    auto triangle = h5_->read_int32(g + "link_triangle");
    auto bary = h5_->read_double(g + "link_bary"), force = h5_->read_double(g + "link_force");
    for (std::size_t i = 0; i < n; ++i) {
      Link& l = slot.add_link();
      l.particle = static_cast<std::uint32_t>(particle[i]);
      l.triangle = static_cast<std::uint32_t>(triangle[i]);
      std::memcpy(l.bary, &bary[2 * i], sizeof l.bary);
      std::memcpy(l.force, &force[3 * i], sizeof l.force);
    }
  }
  slot.finish(scene.substeps);
}

void compare_surface(const SurfaceView& a, const SurfaceView& b, const std::string& file) {
  compare_array<double>({reinterpret_cast<const double*>(a.frames.data()), a.frames.size() * 13},
                        {reinterpret_cast<const double*>(b.frames.data()), b.frames.size() * 13}, file, a.step,
                        "surface frames");
  compare_array(a.x, b.x, file, a.step, "surface x");
  compare_array(a.v, b.v, file, a.step, "surface v");
}

void compare_tractions(const TractionView& a, const TractionView& b, const std::string& file) {
  if (a.traffic == Traffic::Nodal) {
    compare_array(a.nodal, b.nodal, file, a.step, "tractions nodal");
    return;
  }
  std::vector<double> fa, fb;
  std::vector<std::uint32_t> ia, ib;
  for (const auto& l : a.links) { fa.insert(fa.end(), {l.bary[0], l.bary[1], l.force[0], l.force[1], l.force[2]}); ia.insert(ia.end(), {l.particle, l.triangle}); }
  for (const auto& l : b.links) { fb.insert(fb.end(), {l.bary[0], l.bary[1], l.force[0], l.force[1], l.force[2]}); ib.insert(ib.end(), {l.particle, l.triangle}); }
  compare_array<std::uint32_t>(ia, ib, file, a.step, "tractions link (particle, triangle)");
  compare_array<double>(fa, fb, file, a.step, "tractions link (bary xi, eta, force x, y, z)");
}

}  // namespace lbfea::coupling::protocol
