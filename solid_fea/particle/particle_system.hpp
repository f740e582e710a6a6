// All particles of a scene and their time stepping (paper section 2.2). The interface the fluid
// coupling uses (section 2.4): per particle, the surface triangles (fixed topology), node
// positions and velocities in the lab frame, and nodal forces in the lab frame for each step.
//
// Two kinds of particle type:
//  * FeParticleType: a finite-element particle (shell or tetrahedra). K, M, C and the Newmark
//    operator K' (factorised once) are shared by every particle of the type; all its particles are
//    advanced together (one block solve, columns = particles), split across threads in fixed
//    column ranges of at least 8 particles (static schedule: results do not depend on the thread
//    count). Each particle
//    carries a body frame (body_frame.hpp): forces are rotated in, positions and velocities out.
//
// Rigid motion and deformation of an FE particle are split so that rigid motion of any size is
// exact and only the small deformation goes through the linear FE equations:
//  * the particle stores its total linear momentum P and angular momentum L about the centre of
//    mass (lab frame); they change only by the net force and torque of the loads, so a free
//    particle keeps both exactly;
//  * the frame moves with V = (P - R sum m_i v_i) / m and turns with the body angular velocity
//    W = J_def^{-1} (R^T L - sum m_i p_i x v_i) (J_def: inertia of the deformed nodes p_i,
//    v_i: deformation velocities); R is advanced by a midpoint rotation update;
//  * the deformation x (body frame) obeys (2.7) in the rotating frame: Newmark with the loads
//    R^T f_i minus the frame's inertial forces m_i (A + dW/dt x p_i + W x (W x p_i) + 2 W x v_i);
//  * after the step the mean displacement and mean angular displacement left in x (section 2.2)
//    are moved into the frame, and the mean (angular) velocity left in v into the rigid part.
// Fictitious loads use the lumped node masses (exact for lumped mass; for consistent mass an
// approximation of the same order as the deformation).
//  * RigidParticleType: 6 degrees of freedom (no FE matrices), for scenes that need rigid bodies.
// Time step: the Newmark dt of the FE types; rigid particles use the same dt (symplectic Euler on
// momentum and angular momentum, exact rotation update).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "coupling_protocol/checkpoint/checkpoint.hpp"
#include "solid_fea/assembly/corotation.hpp"
#include "solid_fea/assembly/model.hpp"
#include "solid_fea/integrate/newmark.hpp"
#include "solid_fea/particle/body_frame.hpp"

namespace lbfea::solid {

struct FeTypeOptions {
  MassKind mass = MassKind::Lumped;
  Rayleigh damping;
  NewmarkParams newmark;
  SolverKind solver = SolverKind::Sparse;
  /// Shells: each triangle's own rotation taken out before its linear stiffness acts
  /// (assembly/corotation.hpp); off, the paper's linear shell in the body frame.
  bool corotational = false;
  /// Corotational: passes after the first that re-evaluate the correction at the step's end (each
  /// one more solve); 0 evaluates it at the Newmark predictor only. On the suspension's membrane
  /// passes change the energy error little (test Corotation.ACurledCellReleasedKeepsItsEnergy)
  /// and each costs an evaluation and a solve in every contact iteration.
  int corotation_passes = 0;
};

class FeParticleType {
 public:
  /// `model` in any placement: it is moved so its centre of mass is the origin.
  /// `surface`: triangles on the model's node numbering (a shell's own elements, or a tet
  /// mesh's boundary).
  FeParticleType(std::string name, FeModel model, std::vector<std::array<int, 3>> surface,
                 FeTypeOptions options);

  const std::string& name() const { return name_; }
  const FeModel& model() const { return model_; }
  const std::vector<std::array<int, 3>>& surface() const { return surface_; }
  const SparseMatrix& K() const { return K_; }
  const SparseMatrix& M() const { return M_; }
  const NewmarkStepper& stepper() const { return *stepper_; }
  const FrameFit& frame_fit() const { return fit_; }
  const FeTypeOptions& options() const { return options_; }
  Vec3 reference_offset() const { return offset_; }  ///< centre of mass of the model as given
  /// The corotated elements (options().corotational), or null.
  const CorotatedShells* corotation() const { return corotation_.get(); }

 private:
  std::string name_;
  FeModel model_;
  std::vector<std::array<int, 3>> surface_;
  FeTypeOptions options_;
  SparseMatrix K_, M_;
  std::unique_ptr<NewmarkStepper> stepper_;
  std::unique_ptr<const CorotatedShells> corotation_;
  FrameFit fit_;
  Vec3 offset_ = Vec3::Zero();
};

/// A rigid body held on one body axis by a spring and a damper (no other motion): the mass-spring-
/// damper boundary of the coupling-stability experiments (paper section 2.7). Integrated with
/// Newmark (beta, gamma) on the axial displacement s from the particle's initial centre:
///   m s'' + b s' + k s = F . axis.
struct Tether {
  Vec3 axis = Vec3::UnitZ();  ///< body axes
  double stiffness = 0.0;     ///< k (force per displacement)
  double damping = 0.0;       ///< b (force per velocity)
  double beta = 0.25, gamma = 0.5;
};

struct RigidParticleType {
  std::string name;
  SurfaceMesh surface;  ///< centre of mass at the origin
  double mass = 1;
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity();  ///< about the centre of mass, body axes
  std::optional<Tether> tether;  ///< set: moves only along the tether's axis
  /// Held in place: the velocity and spin follow the loads (a free body's momenta), but the
  /// centre and the orientation do not move. The instantaneous problem of a configuration that is
  /// not advected (Fig. 11's cubic array): at steady state the body is force- and torque-free,
  /// with the velocity and spin of a free body at that place.
  bool held = false;
  /// Uniform solid of density rho enclosed by a closed, outward surface.
  static RigidParticleType solid_of(std::string name, SurfaceMesh surface, double rho);
};

struct ParticleInit {
  Vec3 position = Vec3::Zero();  ///< centre of mass
  Vec3 rotation = Vec3::Zero();  ///< rotation vector (rad) of the body axes
  Vec3 velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();
};

/// Lab-frame loads on one particle's nodes (all model nodes); empty matrices mean no load.
struct NodalForces {
  Eigen::Matrix3Xd force;
  Eigen::Matrix3Xd moment;  ///< shells only (rotational DOFs)
};

class ParticleSystem {
 public:
  /// `dt`: the time step; 0 takes the Newmark dt of the first FE type added. Every FE type must
  /// use the system's dt (its K' is factorised for it).
  explicit ParticleSystem(int threads = 1, double dt = 0)
      : threads_(threads < 1 ? 1 : threads), dt_(dt) {}

  int add_type(std::shared_ptr<const FeParticleType> type);
  int add_type(RigidParticleType type);
  int add_particle(int type, const ParticleInit& init);

  /// One time step under the given loads (one entry per particle, or an empty vector: no loads).
  void step(const std::vector<NodalForces>& forces);

  long size() const { return static_cast<long>(particles_.size()); }
  double dt() const;
  double time() const { return time_; }
  int threads() const { return threads_; }

  // Per particle, lab frame.
  const std::vector<std::array<int, 3>>& triangles(long p) const;
  long node_count(long p) const;
  Eigen::Matrix3Xd positions(long p) const;
  Eigen::Matrix3Xd velocities(long p) const;
  Pose pose(long p) const;
  Vec3 linear_momentum(long p) const;
  Vec3 angular_momentum(long p) const;  ///< about the lab origin
  double kinetic_energy(long p) const;
  /// x' K x / 2 in the body frame, the corotated elements' sum for a corotational type (rigid: 0,
  /// tethered: k s^2 / 2).
  double strain_energy(long p) const;
  const FeParticleType* fe_type(long p) const;

  /// Per particle: whether the evolving state is finite (FE displacements, velocities and
  /// accelerations, frame pose and momenta; rigid pose, velocity and momenta) and the largest
  /// |body-frame displacement| of any DOF (FE; 0 for rigid). One sweep per FE group along its
  /// row-major blocks: the per-particle accessors each read a column, a stride of the group's
  /// particle count, so a guard that asks every particle every step must not use them.
  struct StateCheck {
    bool finite = true;
    double max_displacement = 0;
    /// Corotational types: the largest element strain of the last step's final evaluation
    /// (CorotatedShells::max_strain); -1 for the others.
    double max_element_strain = -1;
  };
  std::vector<StateCheck> check_state() const;

  /// Body-frame state of an FE particle (DOF layout of its model), for studies and tests.
  Eigen::VectorXd body_displacement(long p) const;
  void set_body_state(long p, const Eigen::VectorXd& x, const Eigen::VectorXd& v);
  /// Moves particle p by dx and adds dv to the velocity of every node (a Galilean change of
  /// frame: a particle crossing a Lees-Edwards face re-enters from the other side). The
  /// deformation, the rotation and the angular momentum about the centre of mass are untouched,
  /// so the particle's internal forces do not change; a tethered particle's anchor moves along.
  void translate(long p, const Vec3& dx, const Vec3& dv);

  /// The evolving state (time; FE displacements, velocities, accelerations, loads, body frames
  /// and momenta; rigid poses, momenta and tethers) into a checkpoint, and back into a system
  /// built from the same case (sections "<prefix>..."; a size mismatch is an InputError).
  void save(coupling::checkpoint::State& out, const std::string& prefix) const;
  void restore(const coupling::checkpoint::Saved& in, const std::string& prefix);

 private:
  struct Rigid {
    Vec3 momentum = Vec3::Zero();          ///< total linear momentum (lab)
    Vec3 angular_momentum = Vec3::Zero();  ///< total, about the centre of mass (lab)
  };
  struct FeGroup {
    std::shared_ptr<const FeParticleType> type;
    StateBlocks state;
    RowBlock force;
    std::vector<Pose> poses;
    std::vector<Rigid> rigid;
    bool accelerations_ready = false;
    // Corotational types: the loads with the correction, where it is evaluated, the step's start.
    RowBlock corotated, evaluate_at;
    StateBlocks at_start;
    std::vector<double> element_strain;  ///< per column, the last evaluation's max_strain
    /// The correction at the predictor of the start state it was evaluated for, per column,
    /// shared by copies of the system: the near-contact iteration of (2.19) restores the state
    /// at t and steps again, and the predictor, so the correction, is the same each time. Keyed
    /// by the start state itself (compared exactly), so a copy that evolved differently
    /// evaluates its own. Copies sharing it must not step concurrently.
    struct CorotationCache {
      StateBlocks start;
      RowBlock correction;
      std::vector<double> strain;
      std::vector<char> valid;
    };
    std::shared_ptr<CorotationCache> corotation_cache;
  };
  struct FrameMotion {
    Vec3 velocity_body, omega_body;  ///< frame velocity and angular velocity, body axes
  };
  FrameMotion frame_motion(const FeGroup& g, long column, const Eigen::Matrix3d& R) const;
  Eigen::VectorXd body_velocity_field(long p) const;
  struct RigidGroup {
    RigidParticleType type;
    std::vector<Pose> poses;
    std::vector<Vec3> velocity, angular_momentum;
    std::vector<Vec3> anchor;            ///< tethered: the initial centre
    std::vector<double> s, sdot, sddot;  ///< tethered: axial displacement, velocity, acceleration
  };
  struct Slot {
    bool fe = true;
    int group = 0;
    long column = 0;
  };
  void step_fe(FeGroup& g, const std::vector<NodalForces>& forces, const std::vector<long>& ids);
  static void step_corotated(const CorotatedShells& co, FeGroup& g, long c0, long c1, bool first,
                             NewmarkWorkspace& work);
  void step_rigid(RigidGroup& g, const std::vector<NodalForces>& forces,
                  const std::vector<long>& ids);
  Vec3 angular_velocity(const RigidGroup& g, long column) const;

  int threads_;
  double dt_ = 0;
  double time_ = 0;
  std::vector<FeGroup> fe_;
  std::vector<RigidGroup> rigid_;
  std::vector<int> type_group_;  // type id -> group index (FE: >= 0, rigid: -1 - index)
  std::vector<Slot> particles_;
  std::vector<std::vector<long>> fe_ids_, rigid_ids_;  // particle ids per group, by column
  std::vector<NewmarkWorkspace> work_;
};

}  // namespace lbfea::solid
