// The solid's case vocabulary as enums, each with one table that maps it to the case file's words:
// the schema's choices come from the table, and the case's values are read through it, so a word
// exists in one place. TypeKind (solid.type.kind), Shape (solid.type.shape), Analysis
// (solid.analysis), Study (solid.verify).
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "coupling_protocol/case/case_file.hpp"

namespace lbfea::solid {

enum class TypeKind { Shell, Solid, Rigid, Oscillator };
enum class Shape { Sphere, Ellipsoid, Rbc, Plate, Gmsh };
enum class Analysis { Transient, Static, Modal };
enum class Study {
  None,
  ShellInflation,
  ShellBreathing,
  PlateBending,  // standalone (studies.hpp)
  CapsuleShear,
  InflatedSphere,
  SettlingSphere,
  SphereStresslet,  // coupled (coupled/verification.hpp)
  PairPassing,      // coupled: two particles passing in shear (paper 2.5's near contact)
  CubicArray,       // coupled: the held simple-cubic array's viscosity (paper 3.5, Fig. 11)
  RbcDeformation    // coupled: a red cell's deformation index in shear (paper 3.6, Fig. 12)
};

/// The word of each value, in the order the schema lists them.
template <class E>
struct Words;
template <>
struct Words<TypeKind> {
  static constexpr std::array<std::pair<TypeKind, const char*>, 4> table{
      {{TypeKind::Shell, "shell"},
       {TypeKind::Solid, "solid"},
       {TypeKind::Rigid, "rigid"},
       {TypeKind::Oscillator, "oscillator"}}};
};
template <>
struct Words<Shape> {
  static constexpr std::array<std::pair<Shape, const char*>, 5> table{
      {{Shape::Sphere, "sphere"},
       {Shape::Ellipsoid, "ellipsoid"},
       {Shape::Rbc, "rbc"},
       {Shape::Plate, "plate"},
       {Shape::Gmsh, "gmsh"}}};
};
template <>
struct Words<Analysis> {
  static constexpr std::array<std::pair<Analysis, const char*>, 3> table{
      {{Analysis::Transient, "transient"},
       {Analysis::Static, "static"},
       {Analysis::Modal, "modal"}}};
};
template <>
struct Words<Study> {
  static constexpr std::array<std::pair<Study, const char*>, 11> table{
      {{Study::None, "none"},
       {Study::ShellInflation, "shell_inflation"},
       {Study::ShellBreathing, "shell_breathing"},
       {Study::PlateBending, "plate_bending"},
       {Study::CapsuleShear, "capsule_shear"},
       {Study::InflatedSphere, "inflated_sphere"},
       {Study::SettlingSphere, "settling_sphere"},
       {Study::SphereStresslet, "sphere_stresslet"},
       {Study::PairPassing, "pair_passing"},
       {Study::CubicArray, "cubic_array"},
       {Study::RbcDeformation, "rbc_deformation"}}};
};

template <class E>
const char* to_string(E e) {
  for (const auto& [v, w] : Words<E>::table)
    if (v == e) return w;
  return "?";
}

/// The schema's choices for E.
template <class E>
std::vector<std::string> words() {
  std::vector<std::string> out;
  for (const auto& [v, w] : Words<E>::table) out.emplace_back(w);
  return out;
}

/// The value of `key` in `t` (validated by the schema against words<E>()).
template <class E>
E read(const coupling::CaseTable& t, const std::string& key) {
  const std::string& s = t.string(key);
  for (const auto& [v, w] : Words<E>::table)
    if (s == w) return v;
  t.fail(key, "is not one of the allowed words");
}

inline TypeKind kind_of(const coupling::CaseTable& type) {
  return read<TypeKind>(type, "kind");
}
inline Shape shape_of(const coupling::CaseTable& type) {
  return read<Shape>(type, "shape");
}
inline Analysis analysis_of(const coupling::CaseTable& solid) {
  return read<Analysis>(solid, "analysis");
}
inline Study study_of(const coupling::CaseTable& solid) {
  return read<Study>(solid, "verify");
}

}  // namespace lbfea::solid
