#include "solid_fea/coupled/placement.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "coupling_protocol/contact/near_contact.hpp"
#include "coupling_protocol/endpoint/participant.hpp"
#include "coupling_protocol/interface/flow_scales.hpp"
#include "solid_fea/app/solid_case.hpp"
#include "solid_fea/packing/packing.hpp"
#include "solid_fea/particle/body_frame.hpp"

namespace lbfea::solid {

namespace proto = coupling::protocol;
using coupling::Case;
using coupling::CaseTable;
using coupling::InputError;
using nlohmann::json;

void add_placement_sections(coupling::Schema& schema) {
  auto& s = schema.section("solid", "");
  s.string("particles_csv")
      .def("")
      .help(
          "file of explicit particles, relative to the case file: header type,x,y,z,rx,ry,rz "
          "(optionally ,vx,vy,vz); rx, ry, rz a rotation vector (rad) as [[solid.particle]] "
          "rotation");
  auto& p = schema
                .section("solid.population",
                         "randomly placed particles of one type, packed "
                         "without overlap (docs/packing.md); repeat for "
                         "several")
                .repeated();
  p.string("type").required().help("name of a [[solid.type]]");
  p.integer("count").def(0).at_least(0).help("number of particles (or give volume_fraction)");
  p.real("volume_fraction")
      .def(0.0)
      .at_least(0.0)
      .less_than(1.0)
      .help(
          "meshed volume of this population over the box volume nx ny nz, rounded to a count (or "
          "give count)");
  p.integer("seed").def(1).at_least(0).help(
      "seed of the random positions and orientations (std::mt19937_64)");
  p.string("velocity")
      .def("flow")
      .choices({"flow", "rest"})
      .help(
          "initial motion: flow = the fluid's undisturbed initial velocity at the centre and half "
          "its vorticity as spin; rest = still");
  auto& k =
      schema.section("solid.packing", "how populations are packed (docs/packing.md)").optional();
  k.real("min_gap").def(1.5).greater_than(0.0).help(
      "clear gap required between particle surfaces (their convex hulls), lattice units; "
      "without [contact] above sqrt 2, so that no lattice link crosses two surfaces (the fluid "
      "refuses that)");
  k.real("wall_gap")
      .def(1.5)
      .at_least(1.0, "the placement check needs a lattice spacing of fluid before a wall")
      .help(
          "clear gap required between a surface and a wall or Lees-Edwards face, lattice units "
          "(at least the placement check's 1; 1.5 leaves room for the first steps' motion)");
  k.integer("max_sweeps").def(20000).at_least(1).help("most Monte-Carlo sweeps");
  k.integer("stall_sweeps")
      .def(1000)
      .at_least(10)
      .help("sweeps without growth of the particles' scale before the packing gives up");
}

namespace {

Vec3 v3(const std::vector<double>& a) {
  return {a[0], a[1], a[2]};
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(trim(field));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

std::string known_types(const Case& c) {
  std::string k;
  for (const auto& t : c.tables("solid.type")) k += (k.empty() ? "" : ", ") + t.string("name");
  return k;
}

bool type_known(const Case& c, const std::string& name) {
  for (const auto& t : c.tables("solid.type"))
    if (t.string("name") == name) return true;
  return false;
}

/// The CSV rows of solid.particles_csv.
std::vector<PlacedParticle> csv_particles(const Case& c) {
  const CaseTable& s = c.table("solid");
  const std::string name = s.string("particles_csv");
  if (name.empty()) return {};
  const std::filesystem::path file = c.path().parent_path() / name;
  std::ifstream in(file);
  if (!in) s.fail("particles_csv", "cannot be read (looked for " + file.string() + ")");
  const std::string shown = file.string();
  static const std::vector<std::string> kColumns = {"type", "x",  "y",  "z",  "rx",
                                                    "ry",   "rz", "vx", "vy", "vz"};
  std::vector<PlacedParticle> out;
  std::string line;
  long n = 0;
  std::size_t columns = 0;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> f = split(t);
    const std::string at = shown + ":" + std::to_string(n) + ": ";
    if (columns == 0) {  // the header
      const bool ok =
          (f.size() == 7 || f.size() == 10) && std::equal(f.begin(), f.end(), kColumns.begin());
      if (!ok)
        throw InputError(at + "the header \"" + t +
                         "\" must be type,x,y,z,rx,ry,rz or type,x,y,z,rx,ry,rz,vx,vy,vz (from " +
                         s.where("particles_csv") + ")");
      columns = f.size();
      continue;
    }
    if (f.size() != columns)
      throw InputError(at + "has " + std::to_string(f.size()) + " fields, the header " +
                       std::to_string(columns) + "; one particle a row");
    if (!type_known(c, f[0]))
      throw InputError(at + "type \"" + f[0] +
                       "\" names no [[solid.type]]; known: " + known_types(c));
    double v[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (std::size_t k = 1; k < columns; ++k) {
      const std::string& x = f[k];
      const auto r = std::from_chars(x.data(), x.data() + x.size(), v[k - 1]);
      if (x.empty() || r.ec != std::errc() || r.ptr != x.data() + x.size() ||
          !std::isfinite(v[k - 1]))
        throw InputError(at + kColumns[k] + " = \"" + x +
                         "\" is not a finite number (lattice units; rotations in rad)");
    }
    PlacedParticle p;
    p.type = f[0];
    p.init.position = {v[0], v[1], v[2]};
    p.init.rotation = {v[3], v[4], v[5]};
    p.init.velocity = {v[6], v[7], v[8]};
    p.source = shown + ":" + std::to_string(n);
    out.push_back(p);
  }
  if (columns == 0)
    throw InputError(shown + ":1: no header; the file must start with type,x,y,z,rx,ry,rz");
  return out;
}

/// A type's meshed surface as the particle system places it at the origin, rotation 0.
packing::Shape shape_of_type(const CaseTable& t, const CaseTable& solid,
                             const std::filesystem::path& dir) {
  const TypeDescription d = build_type(t, solid, dir);
  ParticleSystem sys(1, 0.0);
  const int id = d.fe ? sys.add_type(d.fe) : sys.add_type(*d.rigid);
  sys.add_particle(id, {});
  return packing::make_shape(d.name, sys.positions(0), sys.triangles(0));
}

Eigen::Quaterniond orientation_of(const Vec3& theta) {
  return Eigen::Quaterniond(rotation_from_vector(theta));
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

Eigen::Matrix3Xd type_nodes(const CaseTable& type, const CaseTable& solid,
                            const std::filesystem::path& case_dir) {
  return shape_of_type(type, solid, case_dir).nodes;
}

std::vector<PlacedParticle> explicit_particles(const Case& c) {
  std::vector<PlacedParticle> out;
  long k = 0;
  for (const auto& pt : c.tables("solid.particle")) {
    out.push_back({pt.string("type"),
                   {v3(pt.reals("position")), v3(pt.reals("rotation")), v3(pt.reals("velocity")),
                    v3(pt.reals("angular_velocity"))},
                   "solid.particle[" + std::to_string(k++) + "]"});
  }
  for (auto& p : csv_particles(c)) out.push_back(std::move(p));
  return out;
}

bool has_populations(const Case& c) {
  return !c.tables("solid.population").empty();
}

namespace {

/// The count a population asks for (its count, or its volume fraction of the box in meshed
/// volumes); InputError when less than one particle or when the type cannot fit the box along its
/// axes in any orientation.
long population_count(const CaseTable& pt, const packing::Shape& sh, const packing::Box& box,
                      double min_gap) {
  const double box_volume = box.volume();
  long count = long(pt.integer("count"));
  const double phi = pt.real("volume_fraction");
  if (phi > 0.0) {
    count = std::lround(phi * box_volume / sh.volume);
    if (count < 1)
      pt.fail("volume_fraction", "is less than one " + sh.name + " (meshed volume " +
                                     fmt("%.4g", sh.volume) + ") in the box of volume " +
                                     fmt("%.6g", box_volume));
  }
  // The smallest widths of the hull along its body axes against the room in the box.
  std::array<double, 3> widths{}, room{};
  for (int a = 0; a < 3; ++a) {
    const Vec3 e = Vec3::Unit(a);
    widths[std::size_t(a)] = sh.hull.support(e) + sh.hull.support(-e);
    room[std::size_t(a)] = box.periodic[std::size_t(a)]
                               ? box.size[std::size_t(a)] - min_gap
                               : box.size[std::size_t(a)] - 2.0 * box.wall_clearance;
  }
  std::sort(widths.begin(), widths.end());
  std::sort(room.begin(), room.end());
  for (int a = 0; a < 3; ++a)
    if (widths[std::size_t(a)] > room[std::size_t(a)])
      pt.fail("type", "does not fit the box in any orientation along its axes: its widths " +
                          fmt("%.4g", widths[0]) + ", " + fmt("%.4g", widths[1]) + ", " +
                          fmt("%.4g", widths[2]) + " against the room " + fmt("%.4g", room[0]) +
                          ", " + fmt("%.4g", room[1]) + ", " + fmt("%.4g", room[2]) +
                          " (walls keep one spacing, periodic axes min_gap); widen the box");
  return count;
}

/// The packed populations' particles appended to the scene's list (and to `all`), in case order,
/// each at rest or moving with the undisturbed flow at its centre.
void add_population_particles(const Case& c, const packing::Problem& prob, const packing::Result& r,
                              std::vector<packing::Placement>& all, ScenePlacement& out) {
  const auto& pops = c.tables("solid.population");
  const proto::FlowScales flow = proto::flow_scales(c);
  std::size_t k = 0;
  for (std::size_t q = 0; q < prob.populations.size(); ++q) {
    const CaseTable& pt = pops[q];
    for (long n = 0; n < prob.populations[q].count; ++n, ++k) {
      const packing::Placement& pl = r.particles[k];
      const Eigen::AngleAxisd aa(pl.orientation);
      PlacedParticle p;
      p.type = pt.string("type");
      p.init.position = pl.centre;
      p.init.rotation = aa.angle() * aa.axis();
      if (pt.string("velocity") == "flow") {
        std::array<double, 3> u, w;
        if (!proto::undisturbed_motion(flow, {pl.centre.x(), pl.centre.y(), pl.centre.z()}, u, w))
          pt.fail("velocity",
                  "needs a fluid.initial with one undisturbed profile (rest, uniform, "
                  "couette, poiseuille, shear); fluid.initial = \"" +
                      flow.initial + "\": set velocity = \"rest\"");
        p.init.velocity = {u[0], u[1], u[2]};
        p.init.angular_velocity = {w[0], w[1], w[2]};
      }
      p.source = "population " + std::to_string(q) + " (" + p.type + ") #" + std::to_string(n);
      all.push_back({prob.populations[q].shape, p.init.position, orientation_of(p.init.rotation)});
      out.particles.push_back(std::move(p));
    }
  }
}

/// The packing's report (summary.json's metrics.packing and the log line): what was asked, what the
/// packing reached, and the exact gaps of what the scene will hold, measured on the meshes.
/// `requested`: the particles' total meshed volume, explicit ones included.
void write_report(const packing::Problem& prob, const packing::Result& r,
                  const std::vector<packing::Placement>& all, json pops_json, double requested,
                  ScenePlacement& out) {
  const double box_volume = prob.box.volume();
  // The exact gaps of what the scene will hold (rotation vectors as the particle system reads
  // them), measured on the meshes.
  const double reach = std::max(2.0, 2.0 * prob.min_gap);
  const packing::Gaps g = packing::measure_gaps(prob.box, prob.shapes, all, reach);
  double volume = 0.0;
  for (const auto& p : all) volume += prob.shapes[std::size_t(p.shape)].volume;
  const double phi = volume / box_volume;
  out.packing = {
      {"method",
       "Monte-Carlo growth of convex hulls (solid_fea/packing/packing.hpp, docs/packing.md)"},
      {"populations", pops_json},
      {"particles", long(all.size())},
      {"volume_fraction", phi},
      {"volume_fraction_requested", requested / box_volume},
      {"min_gap_required", prob.min_gap},
      {"min_surface_gap", std::isfinite(g.surface) ? json(g.surface) : json(nullptr)},
      {"min_surface_gap_meaning",
       "smallest distance between two triangulated surfaces (periodic images included), exact; "
       "null when no two surfaces come within " +
           fmt("%g", reach)},
      {"closest_pair", {g.pair_a, g.pair_b}},
      {"min_wall_gap", std::isfinite(g.wall) ? json(g.wall) : json(nullptr)},
      {"wall_gap_required", prob.box.wall_clearance},
      {"nested", g.nested},
      {"sweeps", r.sweeps},
      {"restarts", r.restarts},
      {"acceptance", r.acceptance},
      {"seconds", r.seconds},
      {"walls", {!prob.box.periodic[0], !prob.box.periodic[1], !prob.box.periodic[2]}}};
  char line[400];
  std::snprintf(
      line, sizeof line,
      "packing: %ld particles in %gx%gx%g, volume fraction %.4f (requested %.4f), min "
      "surface gap %.4g (required %g), min wall gap %.4g, %ld sweeps (%ld restarts), %.2f s",
      long(all.size()), prob.box.size[0], prob.box.size[1], prob.box.size[2], phi,
      requested / box_volume, g.surface, prob.min_gap, g.wall, r.sweeps, r.restarts, r.seconds);
  out.summary = line;
}

}  // namespace

ScenePlacement place_particles(const Case& c, const proto::Region& region) {
  ScenePlacement out;
  out.particles = explicit_particles(c);
  const auto& pops = c.tables("solid.population");
  if (pops.empty()) return out;
  const CaseTable& solid = c.table("solid");
  const CaseTable* settings = c.has("solid.packing") ? &c.table("solid.packing") : nullptr;
  const double min_gap = settings ? settings->real("min_gap") : 1.5;
  if (!(min_gap > std::sqrt(2.0)) && !coupling::contact::read_contact(c).enabled)
    settings->fail("min_gap",
                   "must be above sqrt 2 = 1.41421 without [contact]: a D3Q19 link is up to sqrt 2 "
                   "long, two surfaces closer than that may cut the same link, and the fluid "
                   "refuses that at step 0; raise min_gap or enable [contact] (whose fluid keeps "
                   "the nearer crossing)");
  packing::Problem prob;
  prob.min_gap = min_gap;
  if (settings) {
    prob.max_sweeps = settings->integer("max_sweeps");
    prob.stall_sweeps = settings->integer("stall_sweeps");
  }
  for (int a = 0; a < 3; ++a) {
    prob.box.size[std::size_t(a)] = double(region.box[std::size_t(a)]);
    // Lees-Edwards faces are periodic to the packing: at t = 0, when it places the cells, the
    // image boxes are not displaced yet (Delta(0) = 0), and particles may cross the faces.
    prob.box.periodic[std::size_t(a)] =
        region.periodic[std::size_t(a)] || region.sheared[std::size_t(a)];
  }
  prob.box.wall_clearance = settings ? settings->real("wall_gap") : 1.5;
  // Shapes of every type in use.
  std::map<std::string, int> shape_id;
  auto shape_for = [&](const std::string& name) {
    auto it = shape_id.find(name);
    if (it != shape_id.end()) return it->second;
    for (const auto& t : c.tables("solid.type"))
      if (t.string("name") == name) {
        prob.shapes.push_back(shape_of_type(t, solid, c.path().parent_path()));
        return shape_id[name] = int(prob.shapes.size()) - 1;
      }
    throw InputError("type " + name + " names no [[solid.type]]");
  };
  std::vector<packing::Placement> all;
  for (const auto& p : out.particles) {
    prob.fixed.push_back({shape_for(p.type), p.init.position, orientation_of(p.init.rotation)});
    all.push_back(prob.fixed.back());
  }
  const double box_volume = prob.box.volume();
  double requested = 0.0;
  json pops_json = json::array();
  for (const auto& pt : pops) {
    const int sid = shape_for(pt.string("type"));
    const packing::Shape& sh = prob.shapes[std::size_t(sid)];
    const long count = population_count(pt, sh, prob.box, min_gap);
    requested += double(count) * sh.volume;
    prob.populations.push_back({sid, count, std::uint64_t(pt.integer("seed"))});
    pops_json.push_back({{"type", sh.name},
                         {"count", count},
                         {"seed", pt.integer("seed")},
                         {"meshed_volume", sh.volume},
                         {"volume_fraction", double(count) * sh.volume / box_volume}});
  }
  double fixed_volume = 0.0;
  for (const auto& f : prob.fixed) fixed_volume += prob.shapes[std::size_t(f.shape)].volume;
  const CaseTable& first = pops.front();
  const std::string key = first.real("volume_fraction") > 0.0 ? "volume_fraction" : "count";
  if (requested + fixed_volume >= box_volume)
    first.fail(key, "asks for particles of more volume (" + fmt("%.6g", requested + fixed_volume) +
                        ") than the box holds (" + fmt("%.6g", box_volume) + ")");
  const packing::Result r = packing::pack(prob);
  if (!r.done) {
    const double s3 = r.scale * r.scale * r.scale;
    long total = 0;
    for (const auto& p : prob.populations) total += p.count;
    first.fail(
        key,
        "cannot be packed at solid.packing.min_gap = " + fmt("%g", min_gap) + ": " + r.why +
            " after " + std::to_string(r.sweeps) + " sweeps with the population particles at " +
            fmt("%.3f", r.scale) + " of their size, which is a volume fraction of " +
            fmt("%.3f", (s3 * requested + fixed_volume) / box_volume) + " of the requested " +
            fmt("%.3f", (requested + fixed_volume) / box_volume) + "; what fits is about " +
            std::to_string(long(std::floor(s3 * total))) +
            " particles of full size (that fraction): lower the count or the "
            "volume fraction, widen the box, or lower min_gap (above sqrt 2 without [contact])");
  }
  add_population_particles(c, prob, r, all, out);
  write_report(prob, r, all, std::move(pops_json), requested + fixed_volume, out);
  return out;
}

}  // namespace lbfea::solid
