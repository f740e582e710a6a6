// The scales of the flow a coupled case sets up, as the solid needs them for its nondimensional
// keys and checks (solid.capillary_number, the stresslet and settling references): the dynamic
// viscosity mu = rho0 (tau - 1/2) / 3 (rho0 = 1, lattice units), a membrane's interior viscosity
// mu_in = rho_in (tau_in - 1/2) / 3 (fluid.interior_tau or fluid.interior_viscosity,
// fluid.interior_density) and the shear rate
// of the box's moving y walls, (u_x(y_high) - u_x(y_low)) / ny. Read from the case's [fluid] table
// with the fluid solver's defaults (units/lattice_units.hpp, which the fluid's schema uses too);
// the fluid validates that table itself. This is the one place outside fluid_lbm that reads [fluid]
// keys, so the two solvers cannot disagree on them.
#pragma once

#include <array>
#include <string>

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/interface/region.hpp"

namespace lbfea::coupling::protocol {

struct FlowScales {
  double viscosity = 0.0;           ///< dynamic, lattice units (rho0 = 1)
  double interior_viscosity = 0.0;  ///< dynamic, inside membranes (= viscosity without a contrast)
  double shear_rate = 0.0;  ///< moving y walls' (u_high - u_low) / ny, or fluid.shear_rate between
                            ///< Lees-Edwards y faces; else 0
  bool lees_edwards = false;  ///< the y faces are Lees-Edwards (unbounded shear, paper 2.6)
  /// fluid.lees_edwards_offset = "held": the faces' offset stays 0 (a configuration that is not
  /// advected); the velocity jump is still gammadot ny.
  bool lees_edwards_offset_held = false;
  /// The rate of the faces' offset Delta: gammadot ny, or 0 when held.
  double lees_edwards_offset_velocity() const {
    return lees_edwards && !lees_edwards_offset_held ? shear_rate * double(ny) : 0.0;
  }
  double density = 1.0;  ///< reference fluid density (the lattice's rho0)
  long nx = 0, ny = 0, nz = 0;
  bool periodic[3] = {true, true, true};  ///< per axis: periodic faces (else walls at 0 and n)
  /// Per face (2 axis + side): a moving wall's velocity (fluid.<face>_velocity), else zero.
  std::array<std::array<double, 3>, 6> wall_velocity{};
  /// The fluid's initial state (fluid.initial) as far as the solid needs it: the undisturbed
  /// velocity a particle placed in it should start with (undisturbed_velocity below).
  std::string initial = "rest";
  std::array<double, 3> initial_velocity{0.0, 0.0, 0.0};  ///< fluid.initial_velocity ("uniform")
  double body_force_x = 0.0;                              ///< fluid.body_force[0] ("poiseuille")
  /// The whole box as a Region (what a single participant owns).
  Region whole_box() const {
    return Region::whole({nx, ny, nz}, {periodic[0], periodic[1], periodic[2]},
                         {false, lees_edwards, false});
  }
};

/// The x offset of the image box above the Lees-Edwards faces at lattice time t (paper 2.6):
/// Delta = U t reduced to [0, nx), U = gammadot ny the velocity jump across the box. The fluid's
/// faces and images and the solid's move of a particle across a face use this one function, so
/// a particle moved across lands exactly where the fluid saw its image.
double lees_edwards_offset(double velocity, long t, long nx);

/// InputError when the case has no [fluid] table.
FlowScales flow_scales(const Case& c);

/// The fastest speed the boundaries impose (lattice units) and the fluid key that sets it: moving
/// walls' |u|, Lees-Edwards faces' |gammadot| ny / 2 from the mid-plane, a uniform initial state's
/// |u|; {0, ""} when none. Mach = speed / c_s.
struct BoundarySpeed {
  double speed = 0.0;
  std::string key;  ///< "y_high_velocity", "shear_rate", "initial_velocity"
};
BoundarySpeed max_boundary_speed(const FlowScales& f);

/// The undisturbed velocity of the fluid's initial state at x (the fluid's initial_field: rest,
/// uniform, the Couette, Poiseuille and shear profiles in y, node i at i + 1/2) and half its
/// vorticity (the spin of a torque-free sphere in it). False for a state without one simple
/// profile (taylor_green): the caller then asks for an explicit velocity.
bool undisturbed_motion(const FlowScales& f, const std::array<double, 3>& x,
                        std::array<double, 3>& velocity, std::array<double, 3>& spin);

}  // namespace lbfea::coupling::protocol
