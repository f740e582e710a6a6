#include "solid_fea/coupled/scene.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "coupling_protocol/endpoint/participant.hpp"
#include "solid_fea/coupled/placement.hpp"
#include "solid_fea/mesh/generators.hpp"
#include "solid_fea/particle/body_frame.hpp"
#include "solid_fea/particle/surface_diagnostics.hpp"

namespace lbfea::solid {

namespace proto = coupling::protocol;
using coupling::Case;
using coupling::CaseTable;

double CoupledScene::mass(long p) const {
  if (const FeParticleType* T = system.fe_type(p)) return T->frame_fit().total;
  return types[std::size_t(bodies[std::size_t(p)].type)].rigid->mass;
}

std::vector<Eigen::Matrix3Xd> CoupledScene::positions() const {
  std::vector<Eigen::Matrix3Xd> xs(std::size_t(system.size()));
  for (long p = 0; p < system.size(); ++p) xs[std::size_t(p)] = system.positions(p);
  return xs;
}

double mean_radius(const Eigen::Matrix3Xd& x, const Vec3& c) {
  double s = 0;
  for (long i = 0; i < x.cols(); ++i) s += (x.col(i) - c).norm();
  return x.cols() ? s / double(x.cols()) : 0.0;
}

double shell_modulus_for_capillary_number(const CaseTable& t, double Ca,
                                          const proto::FlowScales& flow) {
  if (!(Ca > 0.0) || kind_of(t) != TypeKind::Shell) return 0.0;
  const double a = t.real("radius"), nu = t.real("nu");
  const double Gs = flow.viscosity * flow.shear_rate * a / Ca;
  return 2.0 * (1.0 + nu) * Gs / t.real("thickness");
}

namespace {

/// Half-extents of a type's built-in shape along its body axes, with 1 % to spare for the volume
/// fit (which scales the inscribed mesh out by 0.5 % at R = 10, l_FEA = 2); zero when not known
/// from the case alone (a Gmsh mesh; an oscillator's plate spans the box on purpose).
Vec3 body_half_extents(const CaseTable& t) {
  const Shape shape = shape_of(t);
  if (kind_of(t) == TypeKind::Oscillator) return Vec3::Zero();
  constexpr double kFitMargin = 1.01;
  if (shape == Shape::Sphere) return Vec3::Constant(kFitMargin * t.real("radius"));
  if (shape == Shape::Ellipsoid) {
    const auto& a = t.reals("semi_axes");
    return kFitMargin * Vec3(a[0], a[1], a[2]);
  }
  if (shape == Shape::Rbc) {  // a disc in the body x-y plane, thin along body z
    const double R0 = 0.5 * t.real("diameter");
    double h = 0.0;
    for (int k = 0; k <= 1000; ++k) h = std::max(h, evans_fung_half_thickness(k / 1000.0, R0));
    return kFitMargin * Vec3(R0, R0, h);
  }
  return Vec3::Zero();
}

Body body_of(const TypeDescription& d, int type) {
  Body b;
  b.type = type;
  b.membrane = d.kind == TypeKind::Shell || d.kind == TypeKind::Oscillator;
  b.closed = d.kind != TypeKind::Oscillator;
  b.displaces_fluid = !b.membrane;
  return b;
}

/// Adds particle p to the protocol's table and fills its Body's triangles and start measures.
void announce(CoupledScene& s, long p) {
  Body& b = s.bodies[std::size_t(p)];
  const auto& tris = s.system.triangles(p);
  s.table.add_particle(std::uint32_t(b.type), std::uint32_t(s.system.node_count(p)),
                       std::uint32_t(tris.size()),
                       b.membrane ? proto::BodyKind::Membrane : proto::BodyKind::Solid);
  for (const auto& t : tris)
    for (int v = 0; v < 3; ++v) {
      s.table.triangles.push_back(std::uint32_t(t[std::size_t(v)]));
      b.triangles.push_back(std::int32_t(t[std::size_t(v)]));
    }
  if (!b.closed) return;
  const Eigen::Matrix3Xd x = s.system.positions(p);
  const SurfaceMeasures m = measure_surface({x.data(), std::size_t(x.size())}, b.triangles);
  b.volume0 = m.volume;
  b.mean_radius0 = mean_radius(x, m.centroid);
}

}  // namespace

CoupledScene build_scene(const Case& c, const proto::CouplingConfig& cfg,
                         const proto::FlowScales& flow, coupling::Log& log,
                         const proto::Region& owned) {
  const CaseTable& s = c.table("solid");
  const double Ca = s.real("capillary_number");
  int threads = static_cast<int>(s.integer("threads"));
  if (threads == 0) threads = omp_get_max_threads();
  CoupledScene scene{{}, ParticleSystem(threads, double(cfg.substeps)), {}, {}, {}};
  std::map<std::string, int> ids;
  for (const auto& t : c.tables("solid.type")) {
    scene.types.push_back(build_type(t, s, c.path().parent_path(),
                                     shell_modulus_for_capillary_number(t, Ca, flow),
                                     double(cfg.substeps)));
    const TypeDescription& d = scene.types.back();
    log.info("type " + d.name + " (" + to_string(d.kind) + ", " + to_string(d.shape) +
             "): " + describe(d.quality));
    ids[d.name] = d.fe ? scene.system.add_type(d.fe) : scene.system.add_type(*d.rigid);
  }
  const proto::Region whole = proto::Region::whole(owned.box, owned.periodic, owned.sheared);
  const ScenePlacement placed = place_particles(c, whole);
  if (!placed.summary.empty()) log.info(placed.summary);
  scene.packing = placed.packing;
  for (const auto& pt : placed.particles) {
    if (!owned.owns({pt.init.position.x(), pt.init.position.y(), pt.init.position.z()})) continue;
    const int type = ids.at(pt.type);
    scene.system.add_particle(type, pt.init);
    scene.bodies.push_back(body_of(scene.types[std::size_t(type)], type));
  }
  scene.table = proto::scene_settings(cfg);
  for (long p = 0; p < scene.size(); ++p) announce(scene, p);
  return scene;
}

namespace {

/// Why a particle whose nodes, turned by rotation vector th, span [lo, hi] about its centre x
/// (world axes) does not fit the box: the key ("type" or "position") and a message to follow
/// "key = value"; an empty key when it fits.
std::pair<std::string, std::string> misplacement(const Eigen::Matrix3Xd& nodes, const Vec3& x,
                                                 const Vec3& th, const proto::Region& box) {
  const long n[3] = {box.box[0], box.box[1], box.box[2]};
  static const char* axis[3] = {"x", "y", "z"};
  // The extent of the turned mesh itself: a bounding box of the turned body box would refuse a
  // tilted disc that fits (a dense packing's CSV, cells a spacing from the walls).
  const Eigen::Matrix3Xd turned = rotation_from_vector(th) * nodes;
  const Vec3 lo = turned.rowwise().minCoeff(), hi = turned.rowwise().maxCoeff();
  // A particle may cross a periodic face and a Lees-Edwards face (its image is seen from the
  // other side, shifted), but must not meet its own image: between Lees-Edwards faces it needs a
  // link to spare on each side (the fluid's check_wall_clearance). Walls first (the channel a
  // particle must fit), then the periodic and sheared extents.
  for (int pass = 0; pass < 2; ++pass)
    for (int a = 0; a < 3; ++a) {
      const bool sheared = box.sheared[std::size_t(a)];
      const bool wraps = box.periodic[std::size_t(a)] || sheared;
      if (n[a] <= 0 || wraps != (pass == 1)) continue;
      const double r = 0.5 * (hi[a] - lo[a]);  // the half-extent the messages name
      char buf[400];
      const double room = sheared ? double(n[a]) - 2.0 : double(n[a]);
      if (wraps && 2.0 * r >= room) {
        std::snprintf(buf, sizeof buf,
                      "places a particle of half-extent %g along %s in a %s extent of %ld: "
                      "it would meet its own image%s; use a smaller particle or a larger box",
                      r, axis[a], sheared ? "Lees-Edwards" : "periodic", n[a],
                      sheared ? " (it needs a spacing to spare on each side)" : "");
        return {"type", buf};
      }
      // Walls at 0 and n (halfway bounce-back, node i at i + 1/2): a surface needs more than one
      // spacing of fluid before the wall (its links must end on fluid nodes).
      if (!wraps && (x[a] + lo[a] < 1.0 || x[a] + hi[a] > double(n[a]) - 1.0)) {
        const double from = 1.0 - lo[a], to = double(n[a]) - 1.0 - hi[a];
        if (from > to)
          std::snprintf(
              buf, sizeof buf,
              "puts a particle of half-extent %g along %s between the walls at 0 and %ld: it is "
              "larger than the channel (its extent and a lattice spacing on each side need %g); "
              "use a smaller particle, turn it (rotation) or widen the box",
              r, axis[a], n[a], 2.0 * r + 2.0);
        else
          std::snprintf(
              buf, sizeof buf,
              "puts a particle of half-extent %g along %s at %s = %g, within one lattice spacing "
              "of (or through) the walls at 0 and %ld; a particle must fit between them with a "
              "spacing to spare: %s between %g and %g",
              r, axis[a], axis[a], x[a], n[a], axis[a], from, to);
        return {"position", buf};
      }
    }
  return {};
}

}  // namespace

void check_placement(const Case& c, const proto::Region& box) {
  // Types whose extent the case alone fixes (a built-in shape; not an oscillator's plate, which
  // spans the box on purpose, nor a Gmsh mesh), meshed once each when a particle uses them.
  std::map<std::string, const coupling::CaseTable*> checked;
  for (const auto& t : c.tables("solid.type"))
    if (!body_half_extents(t).isZero()) checked[t.string("name")] = &t;
  std::map<std::string, Eigen::Matrix3Xd> nodes;
  const auto& entries = c.tables("solid.particle");
  const std::vector<PlacedParticle> all = explicit_particles(c);
  for (std::size_t k = 0; k < all.size(); ++k) {
    const PlacedParticle& p = all[k];
    const auto it = checked.find(p.type);
    if (it == checked.end()) continue;
    if (!nodes.count(p.type))
      nodes[p.type] = type_nodes(*it->second, c.table("solid"), c.path().parent_path());
    const auto [key, why] = misplacement(nodes[p.type], p.init.position, p.init.rotation, box);
    if (key.empty()) continue;
    if (k < entries.size()) entries[k].fail(key, why);
    char at[160];
    std::snprintf(at, sizeof at, "%s = [%g, %g, %g]", key == "type" ? "type" : "x, y, z",
                  p.init.position.x(), p.init.position.y(), p.init.position.z());
    throw coupling::InputError(p.source + ": " + (key == "type" ? "type " + p.type : at) + " " +
                               why);
  }
  if (has_populations(c)) place_particles(c, box);  // packs; InputError when it cannot
}

}  // namespace lbfea::solid
