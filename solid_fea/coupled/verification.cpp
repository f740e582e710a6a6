#include "solid_fea/coupled/verification.hpp"

#include "solid_fea/coupled/cubic_array_reference.hpp"

#include "coupling_protocol/units/dimensionless.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace lbfea::solid {

using coupling::Case;
using nlohmann::json;

namespace {

const coupling::CaseTable& first_type(const Case& c) {
  return c.tables("solid.type").front();
}

/// The first type must be a `kind` sphere and the case must hold exactly one particle.
void need_one_sphere(const Case& c, TypeKind kind, const char* what) {
  const auto& s = c.table("solid");
  const auto& t = first_type(c);
  if (kind_of(t) != kind || shape_of(t) != Shape::Sphere)
    s.fail("verify", std::string("needs the first [[solid.type]] to be a ") + to_string(kind) +
                         " sphere (" + what + ")");
  if (c.tables("solid.particle").size() != 1)
    s.fail("verify", "needs exactly one [[solid.particle]]");
}

void need_shear(const Case& c, const char* study) {
  if (coupling::protocol::flow_scales(c).shear_rate == 0.0)
    c.table("solid").fail("verify", std::string(study) + " needs moving y walls (a shear flow)");
}

void check_capsule(const Case& c) {
  need_one_sphere(c, TypeKind::Shell, "paper 3.2");
  need_shear(c, "capsule_shear");
}
void check_inflated(const Case& c) {
  need_one_sphere(c, TypeKind::Shell, "paper 3.1");
}
void check_stresslet(const Case& c) {
  need_one_sphere(c, TypeKind::Rigid, "paper 3.5");
  need_shear(c, "sphere_stresslet");
}
void check_settling(const Case& c) {
  const auto& s = c.table("solid");
  if (kind_of(first_type(c)) == TypeKind::Shell)
    s.fail("verify", "settling_sphere needs a rigid or solid sphere");
  const auto& g = s.reals("gravity");
  if (g[0] == 0.0 && g[1] == 0.0 && g[2] == 0.0)
    s.fail("verify", "settling_sphere needs solid.gravity");
}

void evaluate_capsule(const StudyInputs& in, json& m) {
  const TypeDescription& T = in.scene.types.front();
  const double nu = T.shell.material.nu, a = first_type(in.c).real("radius");
  const double ca = coupling::units::capillary_number(in.flow.viscosity, in.flow.shear_rate, a,
                                                      T.shell.membrane_shear_modulus());
  const double ref = 1.25 * (2.0 + nu) / (1.0 + nu) * ca;
  const double D = in.particle0["taylor_D"];
  m["capillary_number"] = ca;
  m["reference"] = ref;
  m["reference_meaning"] =
      "(5/4)(2 + nu)/(1 + nu) Ca_G, Barthes-Biesel & Rallison 1981 (paper 3.2), small Ca";
  m["value"] = D;
  m["relative_error"] = std::abs(D - ref) / ref;
  m["inclination_deg"] = in.particle0["inclination_deg"];
}

void evaluate_inflated(const StudyInputs& in, json& m) {
  const TypeDescription& T = in.scene.types.front();
  const auto& d = in.diagnostics;
  const double R = first_type(in.c).real("radius");
  const double area = d.mean(0, in.average_from, [](const ParticleRow& r) { return r.area; });
  const double P =
      d.mean(0, in.average_from, [](const ParticleRow& r) { return r.radial_force; }) / area;
  const double dR = in.particle0["mean_radius_change"];
  const double ref =
      P * R * R * (1.0 - T.shell.material.nu) / (2.0 * T.shell.material.E * T.shell.thickness);
  m["pressure_from_tractions"] = P;
  m["reference"] = ref;
  m["reference_meaning"] =
      "P R^2 (1 - nu) / (2 E t), thin sphere (paper 3.1), P = the mean outward traction over the "
      "window";
  m["value"] = dR;
  m["relative_error"] = std::abs(dR - ref) / std::abs(ref);
  const double final_r =
      d.mean(0, in.average_from, [](const ParticleRow& r) { return r.mean_radius; });
  const double period = d.oscillation_period(0, final_r);
  const double rho = T.shell.material.rho;
  m["oscillation_period"] = std::isfinite(period) ? json(period) : json(nullptr);
  m["breathing_period_in_vacuo"] =
      2.0 * M_PI * R * std::sqrt(rho * (1.0 - T.shell.material.nu) / (2.0 * T.shell.material.E));
}

void evaluate_stresslet(const StudyInputs& in, json& m) {
  const double D = 2.0 * first_type(in.c).real("radius");
  const double ref = 5.0 / 6.0 * M_PI * in.flow.viscosity * D * D * D * (0.5 * in.flow.shear_rate);
  const double S12 = in.particle0["S12"];
  m["reference"] = ref;
  m["reference_meaning"] =
      "(5/6) pi mu D^3 E12, E12 = gammadot / 2: rigid sphere in unbounded shear (paper 3.5)";
  m["value"] = S12;
  m["normalised_stresslet"] = S12 / ref;
  m["relative_error"] = std::abs(S12 - ref) / ref;
  m["omega_z_over_half_shear"] = double(in.particle0["omega_z"]) / (-0.5 * in.flow.shear_rate);
}

/// Haberman & Sayre (1958): the drag correction of a sphere on the axis of a tube, lam = d /
/// D_tube.
double tube_factor(double lam) {
  return (1 - 2.105 * lam + 2.0865 * std::pow(lam, 3) - 1.7068 * std::pow(lam, 5) +
          0.72603 * std::pow(lam, 6)) /
         (1 - 0.75857 * std::pow(lam, 5));
}

void evaluate_settling(const StudyInputs& in, json& m) {
  const auto& t = first_type(in.c);
  const double a = t.real("radius"), rho_s = t.real("rho");
  const double g = in.gravity.norm(), mu = in.flow.viscosity;
  const double U0 = 2.0 * (rho_s - in.flow.density) * g * a * a / (9.0 * mu);
  const auto& v = in.particle0["velocity"];
  const Vec3 V(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  const double U = V.dot(in.gravity) / g;
  // Bracket (Stokes drag grows as the container shrinks: Helmholtz-Korteweg minimum dissipation):
  // the square duct of side L lies between the tube of diameter L inscribed in it and the tube of
  // diameter sqrt(2) L around it.
  const double L = double(std::min(in.flow.nx, in.flow.ny));
  const double lo = tube_factor(2 * a / L), hi = tube_factor(2 * a / (std::sqrt(2.0) * L));
  m["stokes_velocity"] = U0;
  m["value"] = U / U0;
  m["diameter_over_width"] = 2 * a / L;
  m["reference_low"] = lo;
  m["reference_high"] = hi;
  m["within_bracket"] = U / U0 >= lo && U / U0 <= hi;
  m["reynolds_number_stokes"] = U0 * 2.0 * a / mu;
  m["reference_meaning"] =
      "U / U0, U0 = 2 (rho_s - rho_f) g a^2 / (9 mu); bracket: Haberman & Sayre tube of diameter L "
      "(low) and "
      "sqrt(2) L (high), L the channel side";
}

void check_pair(const Case& c) {
  if (c.tables("solid.particle").size() != 2)
    c.table("solid").fail("verify", "pair_passing needs exactly two [[solid.particle]]");
  need_shear(c, "pair_passing");
}

/// Two particles on crossing streamlines of a wall-bounded shear flow, placed symmetrically about
/// the box's centre: the flow is symmetric under the half turn about the vorticity axis through the
/// centre, so the two trajectories are too (c0 + c1 constant), and they pass without overlap (the
/// near-contact model holds them apart). Reports the smallest gap between the undeformed shapes
/// (centre distance less twice the equivalent radius), each particle's lateral (y) displacement
/// from start to end, and symmetry_error, the largest |(c0 + c1)(t) - (c0 + c1)(0)| over the rows,
/// over R. relative_error is symmetry_error (the reference is exact symmetry).
void evaluate_pair(const StudyInputs& in, json& m) {
  const auto& rows = in.diagnostics.rows();
  const double R = std::cbrt(3.0 * in.scene.bodies[0].volume0 / (4.0 * std::numbers::pi));
  Vec3 start0 = Vec3::Zero(), start1 = Vec3::Zero(), end0 = Vec3::Zero(), end1 = Vec3::Zero();
  double gap = 1e300, asym = 0.0;
  bool first = true;
  for (std::size_t k = 0; k + 1 < rows.size(); k += 2) {
    const ParticleRow &a = rows[k], &b = rows[k + 1];
    if (a.particle != 0 || b.particle != 1 || a.step != b.step) continue;
    if (first) {
      start0 = a.centre;
      start1 = b.centre;
      first = false;
    }
    end0 = a.centre;
    end1 = b.centre;
    gap = std::min(gap, (b.centre - a.centre).norm() - 2.0 * R);
    asym = std::max(asym, ((a.centre + b.centre) - (start0 + start1)).norm() / R);
  }
  m["equivalent_radius"] = R;
  m["min_gap"] = gap;
  m["lateral_displacement"] = {end0.y() - start0.y(), end1.y() - start1.y()};
  m["passed"] = (end0.x() - end1.x()) * (start0.x() - start1.x()) < 0.0;
  m["symmetry_error"] = asym;
  m["reference"] = 0.0;
  m["value"] = asym;
  m["relative_error"] = asym;
  m["reference_meaning"] =
      "the half-turn symmetry of the pair: relative_error = max |(c0 + c1)(t) - (c0 + c1)(0)| / R";
}

void check_cubic_array(const Case& c) {
  const auto& s = c.table("solid");
  for (const auto& t : c.tables("solid.type"))
    if (kind_of(t) != TypeKind::Rigid || shape_of(t) != Shape::Sphere ||
        !t.boolean("held_in_place"))
      s.fail("verify",
             "cubic_array needs rigid spheres held in place (kind = \"rigid\", shape = "
             "\"sphere\", held_in_place = true): the problem is the array's instantaneous stress");
  if (c.tables("solid.type").size() != 1)
    s.fail("verify", "cubic_array needs one [[solid.type]] (equal spheres)");
  const auto flow = coupling::protocol::flow_scales(c);
  if (!flow.lees_edwards || !flow.lees_edwards_offset_held || flow.shear_rate == 0.0)
    s.fail("verify",
           "cubic_array needs Lees-Edwards y faces with a shear rate and fluid.lees_edwards_offset "
           "= \"held\" (the array is not advected, so neither are its images)");
}

/// The array's instantaneous viscosity (paper 3.5, Fig. 11). What is imposed: the spheres' centres
/// and orientations stay (held_in_place), the faces' offset stays 0 while they carry the velocity
/// jump gammadot ny, and each sphere's velocity and spin follow the fluid's force and torque from
/// rest. At steady state each sphere is force- and torque-free; by the array's inversion symmetry
/// about each centre a free sphere then moves with the mean flow at its centre, and by the
/// 90-degree turn about z (which reverses E12 but not the vorticity) it spins at -gammadot/2, so
/// its velocity and spin against those are the check that the steady state was reached, and the
/// residual force and torque say how far it is. beta is then mu_r = 1 + sum S12 / (mu gammadot V)
/// (bulk_stress.hpp), block-averaged over the summary's window (its bulk_stress block).
/// How far the held spheres are from the free motion at the end of the summary's window (see
/// evaluate_cubic_array), each the worst over the spheres, in the scales named.
struct FreeMotion {
  double fluid_force = 0.0;  ///< the fluid's |F| at the last row / (6 pi mu a gammadot a)
  double net_force = 0.0;    ///< the window's mean m dv/dt, same scale
  double torque = 0.0;       ///< the window's mean I d(omega)/dt / (8 pi mu a^3 gammadot / 2)
  double velocity = 0.0;     ///< |v - u(centre)| / (gammadot a)
  double spin = 0.0;         ///< |omega + gammadot/2 e_z| / (gammadot / 2)
};

FreeMotion free_motion(const StudyInputs& in, double a) {
  const auto& flow = in.flow;
  const double gd = flow.shear_rate, mu = flow.viscosity;
  const long N = in.scene.size();
  // A held rigid sphere's angular momentum is I omega, I its inertia about the centre.
  const double I = in.scene.types.front().rigid->inertia.trace() / 3.0;
  const double force_scale = 6.0 * M_PI * mu * a * (gd * a);  // Stokes drag at gammadot a
  const double torque_scale = 8.0 * M_PI * mu * a * a * a * (0.5 * gd);  // spin off by gammadot/2
  std::vector<const ParticleRow*> first(std::size_t(N), nullptr), last(std::size_t(N), nullptr);
  for (const ParticleRow& r : in.diagnostics.rows()) {
    if (r.step < in.average_from || r.particle < 0 || r.particle >= N) continue;
    const auto p = std::size_t(r.particle);
    if (!first[p]) first[p] = &r;
    last[p] = &r;
  }
  FreeMotion f;
  for (long p = 0; p < N; ++p) {
    const ParticleRow *r0 = first[std::size_t(p)], *r1 = last[std::size_t(p)];
    if (!r0 || !r1) continue;
    std::array<double, 3> u{}, w{};
    coupling::protocol::undisturbed_motion(flow, {r1->centre.x(), r1->centre.y(), r1->centre.z()},
                                           u, w);
    f.fluid_force = std::max(f.fluid_force, r1->force.norm() / force_scale);
    f.velocity = std::max(f.velocity, (r1->velocity - Vec3(u[0], u[1], u[2])).norm() / (gd * a));
    f.spin = std::max(f.spin, (r1->omega - Vec3(w[0], w[1], w[2])).norm() / (0.5 * gd));
    if (r1->step > r0->step) {  // the window's mean net force and torque, from the momenta
      const double dt = double(r1->step - r0->step);
      f.net_force = std::max(
          f.net_force, in.scene.mass(p) * (r1->velocity - r0->velocity).norm() / dt / force_scale);
      f.torque = std::max(f.torque, I * (r1->omega - r0->omega).norm() / dt / torque_scale);
    }
  }
  return f;
}

void evaluate_cubic_array(const StudyInputs& in, json& m) {
  const auto& flow = in.flow;
  const double a = first_type(in.c).real("radius");
  const double V = double(flow.nx) * double(flow.ny) * double(flow.nz);
  const long N = in.scene.size();
  double mesh_volume = 0.0;
  for (const Body& b : in.scene.bodies) mesh_volume += b.volume0;
  // beta is the summary's bulk-stress mu_r (participant.cpp computes it over the same window
  // before the study runs; a study needs a shear rate, so it is there).
  const double beta = m.at("bulk_stress").at("mu_r").get<double>();
  const FreeMotion free = free_motion(in, a);
  const double phi = double(N) * 4.0 / 3.0 * M_PI * a * a * a / V;
  m["value"] = beta;
  m["beta"] = beta;
  if (const auto ref = cubic_array_beta(phi)) {
    m["reference"] = ref->beta;
    m["reference_uncertainty"] = ref->uncertainty;
    m["relative_error"] = std::abs(beta - ref->beta) / ref->beta;
  } else {
    m["reference"] = nullptr;  // outside the reference's 0.005 <= phi <= 0.5
  }
  m["beta_standard_error"] = m["bulk_stress"]["mu_r_standard_error"];
  m["spheres"] = N;
  m["radius"] = a;
  m["volume_fraction"] = phi;
  m["volume_fraction_mesh"] = mesh_volume / V;
  m["dilute_limit"] = 1.0 + 2.5 * phi;
  m["max_force_over_stokes_drag"] = free.fluid_force;
  m["max_net_force_over_stokes_drag"] = free.net_force;
  m["max_torque_over_rotlet"] = free.torque;
  m["max_velocity_error_over_gammadot_a"] = free.velocity;
  m["max_spin_error_over_half_shear"] = free.spin;
  m["reference_meaning"] =
      "beta = mu_r of the held array (force- and torque-free spheres) against the independent "
      "Stokes solution of the periodic cell (FreeFem++, docs/validation/cubic_array_reference.md; "
      "phi = N (4/3) pi a^3 / V, the nominal radius, which the volume-fitted mesh encloses); "
      "residuals: the "
      "fluid's |F| / (6 pi mu a gammadot a) at the last row, the window's mean net force m dv/dt "
      "and torque I d(omega)/dt / (8 pi mu a^3 gammadot / 2), |v - u(centre)| / (gammadot a), "
      "|omega + gammadot/2 e_z| / (gammadot / 2)";
}

/// A flow chamber (Fig. 12(a)): still y walls and a body force along x.
bool flow_chamber(const coupling::protocol::FlowScales& f) {
  return f.shear_rate == 0.0 && f.body_force_x != 0.0 && !f.periodic[1];
}

/// DI (3.5) of a row's outline seen along z.
double deformation_index(const ParticleRow& r) {
  return (r.profile_D1 - r.profile_D2) / (r.profile_D1 + r.profile_D2);
}

void check_rbc(const Case& c) {
  const auto& s = c.table("solid");
  const auto& t = first_type(c);
  if (kind_of(t) != TypeKind::Shell || shape_of(t) != Shape::Rbc)
    s.fail("verify", "rbc_deformation needs the first [[solid.type]] to be a shell of shape rbc");
  if (c.tables("solid.particle").size() != 1)
    s.fail("verify", "rbc_deformation needs exactly one [[solid.particle]]");
  const auto& r = c.tables("solid.particle").front().reals("rotation");
  if (r[0] != 0.0 || r[1] != 0.0)
    c.tables("solid.particle")
        .front()
        .fail(
            "rotation",
            "rbc_deformation sees the cell along z, the wheel orientation's axis: turn it about z "
            "only (rotation = [0, 0, angle])");
  const coupling::protocol::FlowScales f = coupling::protocol::flow_scales(c);
  if (f.shear_rate == 0.0 && !flow_chamber(f))
    s.fail(
        "verify",
        "rbc_deformation needs a shear flow: moving y walls or Lees-Edwards y faces (Fig. 12(b)), "
        "or y walls and fluid.body_force along x (the flow chamber of Fig. 12(a))");
}

/// The shear rate the cell feels: the walls' or faces' (Fig. 12(b)); in a flow chamber (y walls,
/// body force G along x, Fig. 12(a)) the undisturbed Poiseuille profile's at the cell's starting
/// height y0, G |h/2 - y0| / mu. At y0 = h/4 that is the mean wall stress of (3.7),
/// 3 Q mu / (h^2 w) = G h / 4, over mu: the paper places the cell there for that reason.
double rbc_shear_rate(const StudyInputs& in, double y0) {
  if (!flow_chamber(in.flow)) return std::abs(in.flow.shear_rate);
  return std::abs(in.flow.body_force_x * (0.5 * double(in.flow.ny) - y0)) / in.flow.viscosity;
}

/// Paper 3.6: the cell's outline seen along the vorticity axis (the side view of a cell in the
/// 'wheel' orientation, which a flow-chamber photograph or an ektacytometer's diffraction pattern
/// sees), D1 its major and D2 its minor diameter (ParticleRow::profile_D1, D2). DI (3.5) =
/// (D1 - D2)/(D1 + D2); the elliptic estimate (3.6) = ((D1/D0)^2 - 1)/((D1/D0)^2 + 1), D0 the
/// undeformed diameter, measured the same way on the first row (the mean of its D1 and D2: the
/// node outline, so that the facets' sag is in D0 as in D1). Both are means over the window of
/// their per-row values. value = DI (3.5); the reference is the estimate (3.6), whose relative
/// difference the paper puts at 1 % (3.6 below 3.5): relative_error = (DI_3.5 - DI_3.6) / DI_3.5,
/// signed. axis_tilt_deg: how far the cell's symmetry axis turned away from z by the last row
/// (the paper: at high shear stress the cells precess away from the wheel orientation).
/// Ca_G = mu gammadot a / G_s with the shear rate of rbc_shear_rate.
void evaluate_rbc(const StudyInputs& in, json& m) {
  const double a = 0.5 * first_type(in.c).real("diameter");
  const auto& d = in.diagnostics;
  double D0 = std::nan(""), di_rest = std::nan(""), y0 = std::nan("");
  for (const ParticleRow& r : d.rows())
    if (r.particle == 0) {
      D0 = 0.5 * (r.profile_D1 + r.profile_D2);
      di_rest = deformation_index(r);
      y0 = r.centre.y();
      break;
    }
  const double di35 = d.mean(0, in.average_from, deformation_index);
  const double di36 = d.mean(0, in.average_from, [D0](const ParticleRow& r) {
    const double s = (r.profile_D1 / D0) * (r.profile_D1 / D0);
    return (s - 1.0) / (s + 1.0);
  });
  const Vec3 axis = in.scene.system.pose(0).rotation.col(2);
  const double shear = rbc_shear_rate(in, y0);
  m["capillary_number"] = coupling::units::capillary_number(
      in.flow.viscosity, shear, a, in.scene.types.front().shell.membrane_shear_modulus());
  m["shear_rate_at_cell"] = shear;
  if (flow_chamber(in.flow)) {
    m["flow_chamber_mean_wall_stress"] = std::abs(in.flow.body_force_x) * double(in.flow.ny) / 4.0;
    m["height_over_chamber"] = y0 / double(in.flow.ny);
    m["drift_y"] =
        d.mean(0, in.average_from, [](const ParticleRow& r) { return r.centre.y(); }) - y0;
  }
  m["undeformed_diameter_D0"] = D0;
  // The undeformed mesh's outline is a polygon, not a circle: its DI is the measure's floor.
  m["deformation_index_at_rest"] = di_rest;
  m["D1"] = d.mean(0, in.average_from, [](const ParticleRow& r) { return r.profile_D1; });
  m["D2"] = d.mean(0, in.average_from, [](const ParticleRow& r) { return r.profile_D2; });
  m["deformation_index"] = di35;
  m["deformation_index_elliptic"] = di36;
  m["axis_tilt_deg"] = std::acos(std::min(1.0, std::abs(axis.z()))) * 180.0 / std::numbers::pi;
  m["value"] = di35;
  m["reference"] = di36;
  m["relative_error"] = (di35 - di36) / di35;
  m["reference_meaning"] =
      "the elliptic estimate (3.6) ((D1/D0)^2 - 1)/((D1/D0)^2 + 1) of DI (3.5) = (D1 - D2)/(D1 + "
      "D2), the outline seen along z; relative_error = (DI_3.5 - DI_3.6)/DI_3.5, signed (paper "
      "3.6: about 1 %)";
}

}  // namespace

const std::vector<CoupledStudy>& coupled_studies() {
  static const std::vector<CoupledStudy> table = {
      {Study::CapsuleShear, "3.2", check_capsule, evaluate_capsule},
      {Study::InflatedSphere, "3.1", check_inflated, evaluate_inflated},
      {Study::SettlingSphere, "3.3", check_settling, evaluate_settling},
      {Study::SphereStresslet, "3.5", check_stresslet, evaluate_stresslet},
      {Study::PairPassing, "2.5", check_pair, evaluate_pair},
      {Study::CubicArray, "3.5", check_cubic_array, evaluate_cubic_array},
      {Study::RbcDeformation, "3.6", check_rbc, evaluate_rbc},
  };
  return table;
}

const CoupledStudy* coupled_study(const Case& c) {
  const Study v = study_of(c.table("solid"));
  for (const CoupledStudy& s : coupled_studies())
    if (v == s.id) return &s;
  return nullptr;
}

}  // namespace lbfea::solid
