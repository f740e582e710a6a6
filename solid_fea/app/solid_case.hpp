// The [solid] part of a case file and the standalone run of lbfea-solid (no fluid): its schema,
// the cross-key checks, building particle types and particles from the case, and the run body
// for the three analyses (solid.analysis):
//   transient  Newmark in time under prescribed loads ([solid.load]: uniform pressure, nodal
//              forces, group loads, all scaled by a piecewise-linear time history), surfaces to
//              HDF5/XDMF; free particles (ParticleSystem), or with [[solid.support]] the first
//              type's mesh as one supported structure in the lab frame (constrained_newmark.hpp);
//   static     K x = F with supports (solid.supports, or [[solid.support]] on Gmsh physical
//              groups with [[solid.load.group]] loads: group_conditions.hpp), for verifying
//              elements against classic benchmarks;
//   modal      frequencies of each particle type: six rigid zeros, lowest and highest elastic
//              frequency, recommended dt (< 0.1 T_min, the paper's rule).
// solid.verify names a verification study (studies.hpp) whose reference, relative_error and,
// with solid.refine_l_fea, observed_order go to summary.json's metrics.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/run/run.hpp"
#include "solid_fea/app/vocabulary.hpp"
#include "solid_fea/mesh/gmsh.hpp"
#include "solid_fea/particle/particle_system.hpp"

namespace lbfea::solid {

/// Adds [solid], [[solid.type]], [[solid.particle]], [solid.load], [[solid.support]] and
/// [[solid.load.group]] to `schema`.
void add_solid_sections(coupling::Schema& schema);
coupling::Schema solid_schema();  ///< common sections + solid, with fluid and coupling foreign
void check_solid_case(const coupling::Case& c);

/// A particle type as the case describes it.
struct TypeDescription {
  std::string name;
  TypeKind kind = TypeKind::Shell;
  Shape shape = Shape::Sphere;
  std::shared_ptr<const FeParticleType> fe;  ///< kind shell or solid
  std::shared_ptr<RigidParticleType> rigid;  ///< kind rigid
  std::shared_ptr<const GmshMesh> gmsh;      ///< shape gmsh: the file as read (physical groups)
  MeshQuality quality;
  ShellSection shell;
  Elastic solid;
};

/// `shell_E` > 0 replaces a shell type's Young's modulus (solid.capillary_number sets it); `dt` > 0
/// is the Newmark step (a coupled run's coupling.solid_substeps), else solid.dt.
TypeDescription build_type(const coupling::CaseTable& t, const coupling::CaseTable& solid,
                           const std::filesystem::path& case_dir, double shell_E = 0.0,
                           double dt = 0.0);

coupling::RunResult run_solid(coupling::RunContext& ctx);

/// Modal summary of an FE type for a Newmark step: rigid zeros, omega_min/max, T_min, recommended
/// dt (0.1 T_min, the paper's rule), the Newmark stability limit; warns in `log` when dt exceeds
/// it.
nlohmann::json modal_json(const FeParticleType& T, const NewmarkParams& p, coupling::Log& log,
                          double* omega_max_out);

}  // namespace lbfea::solid
