#include "solid_fea/coupled/stability_advice.hpp"

#include <cstdio>
#include <string>

namespace lbfea::solid {

using nlohmann::json;

double membrane_areal_mass_limit(double l_fea, const StabilityLimits& limits) {
  const double l = l_fea > 0 ? l_fea : 2.0;
  return limits.node_mass_factor * (2.0 / l) * (2.0 / l);
}

namespace {

json mesh_json(const TypeDescription& d) {
  json j = {{"kind", to_string(d.kind)},        {"nodes", d.quality.nodes},
            {"mean_edge", d.quality.mean_edge}, {"min_angle_deg", d.quality.min_angle_deg},
            {"mesh_volume", d.quality.volume},  {"mesh_area", d.quality.area}};
  if (d.kind == TypeKind::Shell) {
    j["E"] = d.shell.material.E;
    j["thickness"] = d.shell.thickness;
    j["membrane_shear_modulus"] = d.shell.membrane_shear_modulus();
  }
  return j;
}

/// The membrane's added-mass and sub-cycling warnings, and the recommendation.
void advise_membrane(const TypeDescription& d, const CouplingStep& step,
                     const StabilityLimits& limits, coupling::Log& log, json& j) {
  const double areal_mass = j["areal_mass"];
  const double limit = membrane_areal_mass_limit(d.quality.mean_edge, limits);
  const double l_mean = d.quality.mean_edge > 0 ? d.quality.mean_edge : 2.0;
  j["areal_mass_recommended_min"] = limit;
  if (areal_mass < limit)
    log.warn("type " + d.name + ": mass per area rho t = " + std::to_string(areal_mass) +
             " is below " + std::to_string(limit) +
             " = 2 (2 / l_FEA)^2 at l_FEA = " + std::to_string(l_mean) +
             " (fluid density 1): the explicit coupling of a fluid-filled membrane is then likely "
             "unstable "
             "(added mass); raise solid.type.rho (the steady shape does not depend on it)");
  if (step.substeps > 1)
    log.warn("type " + d.name + ": coupling.solid_substeps = " + std::to_string(step.substeps) +
             " with a membrane: sub-cycling raises the mass the explicit coupling needs (the 1D "
             "map at tau "
             "0.8: about 2x at k = 2, 4-5x at k = 5, more than 8x at k = 10); prefer k = 1");
  const double t_min = j.contains("modal") ? j["modal"].value("t_min", 0.0) : 0.0;
  const double rho_needed = limit * d.shell.thickness > 0 ? limit / d.shell.thickness : 0.0;
  j["advice"] = {
      {"solid_substeps", 1},
      {"rho_min", rho_needed},
      {"dt_max_paper_rule", 0.1 * t_min},
      {"newmark_beta", "0.25 (1/6 only while dt / T_min <= 0.551)"},
      {"damping_ratios", "0 to 0.1: damps the membrane's modes, does not move the coupling limit"}};
  char buf[400];
  std::snprintf(
      buf, sizeof buf,
      "type %s: recommended: coupling.solid_substeps = 1 (dt = 1 is %.3g T_min), solid.type.rho >= "
      "%.3g "
      "(rho t >= %.2g), newmark_beta = 0.25, damping ratios 0..0.1 (they do not move the coupling "
      "limit); scheme = \"iterated\" where these cannot hold",
      d.name.c_str(), t_min > 0 ? 1.0 / t_min : 0.0, rho_needed, limit);
  log.info(buf);
}

}  // namespace

json advise_type(const TypeDescription& d, const CouplingStep& step, coupling::Log& log,
                 const StabilityLimits& limits) {
  json j = mesh_json(d);
  if (d.fe) {
    j["modal"] = modal_json(*d.fe, {double(step.substeps), step.newmark_beta, step.newmark_gamma},
                            log, nullptr);
    const double ratio = j["modal"].value("dt_over_t_min", 0.0);
    if (ratio > limits.dt_over_t_min)
      log.warn("type " + d.name + ": dt / T_min = " + std::to_string(ratio) +
               " > 1.34: a coupled membrane this stiff stopped in the stability sweeps even with "
               "beta = 1/4; "
               "soften it, raise solid.type.rho, or use coupling.scheme = \"iterated\"");
    j["corotational"] = d.fe->corotation() != nullptr;
    if (d.fe->corotation() && ratio > limits.corotated_dt_over_t_min)
      log.warn("type " + d.name + ": corotational with dt / T_min = " + std::to_string(ratio) +
               " > 0.1 (the paper's rule of 2.2): the corotated force is nonlinear, and the "
               "Newmark step keeps a free cell's energy only to about (dt / T_min)^2 (a curled "
               "cell: 4 % at 0.37, 3e-4 at 0.058; it can blow up at 0.37); soften the shell or set "
               "corotational = false (the solid's dt is at least one lattice step)");
  }
  const double mesh_area = d.quality.area > 0 ? d.quality.area : 1.0;
  j["areal_mass"] = d.fe ? d.fe->frame_fit().total / mesh_area : d.rigid->mass / mesh_area;
  if (d.kind == TypeKind::Shell) advise_membrane(d, step, limits, log, j);
  return j;
}

}  // namespace lbfea::solid
