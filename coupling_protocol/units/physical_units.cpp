#include "coupling_protocol/units/physical_units.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace lbfea::coupling::units {

namespace {

struct UnitSymbol {
  const char* name;
  double si;  ///< the unit's size in SI
  Dimension dim;
};

// Each factor from its definition: 1 dyn = 1 g cm/s^2 = 1e-5 N; 1 P = 1 g/(cm s) = 0.1 Pa s;
// 1 erg = 1 dyn cm = 1e-7 J; 1 dyn/cm = 1e-3 N/m.
const std::vector<UnitSymbol>& table() {
  static const std::vector<UnitSymbol> t = {
      {"m", 1.0, dim::Length},          {"cm", 1e-2, dim::Length},
      {"mm", 1e-3, dim::Length},        {"um", 1e-6, dim::Length},
      {"\xC2\xB5m", 1e-6, dim::Length}, {"micron", 1e-6, dim::Length},
      {"nm", 1e-9, dim::Length},        {"s", 1.0, dim::Time},
      {"ms", 1e-3, dim::Time},          {"us", 1e-6, dim::Time},
      {"\xC2\xB5s", 1e-6, dim::Time},   {"ns", 1e-9, dim::Time},
      {"Hz", 1.0, dim::Rate},           {"kg", 1.0, dim::Mass},
      {"g", 1e-3, dim::Mass},           {"mg", 1e-6, dim::Mass},
      {"N", 1.0, dim::Force},           {"dyn", 1e-5, dim::Force},
      {"Pa", 1.0, dim::Stress},         {"mPa", 1e-3, dim::Stress},
      {"kPa", 1e3, dim::Stress},        {"P", 0.1, dim::Viscosity},
      {"cP", 1e-3, dim::Viscosity},     {"J", 1.0, dim::Energy},
      {"erg", 1e-7, dim::Energy},       {"1", 1.0, dim::None}};
  return t;
}

std::string known_units() {
  std::string s;
  for (const auto& u : table())
    if (std::string(u.name) != "1") s += (s.empty() ? "" : " ") + std::string(u.name);
  return s;
}

Dimension scaled(Dimension d, int p) {
  return {d.length * p, d.mass * p, d.time * p};
}
Dimension sum(Dimension a, Dimension b) {
  return {a.length + b.length, a.mass + b.mass, a.time + b.time};
}

/// One factor "cm^3" or "s^-1" into (SI size, dimension).
Quantity factor(const std::string& word, const std::string& text) {
  std::string name = word;
  int power = 1;
  if (auto hat = word.find('^'); hat != std::string::npos) {
    name = word.substr(0, hat);
    const std::string p = word.substr(hat + 1);
    char* end = nullptr;
    const long v = std::strtol(p.c_str(), &end, 10);
    if (p.empty() || *end != '\0' || v == 0)
      throw std::invalid_argument("\"" + text + "\": the power in \"" + word +
                                  "\" must be a non-zero integer, e.g. cm^3 or s^-1");
    power = int(v);
  }
  for (const auto& u : table())
    if (name == u.name) return {std::pow(u.si, power), scaled(u.dim, power)};
  throw std::invalid_argument("\"" + text + "\": unknown unit \"" + name +
                              "\" (known: " + known_units() + ")");
}

}  // namespace

std::string symbol(Dimension d) {
  if (d == dim::None) return "dimensionless";
  std::string s;
  auto add = [&](const char* base, int p) {
    if (p == 0) return;
    s += (s.empty() ? "" : " ") + std::string(base);
    if (p != 1) s += "^" + std::to_string(p);
  };
  add("L", d.length);
  add("M", d.mass);
  add("T", d.time);
  return s;
}

std::string describe(Dimension d) {
  struct Named {
    Dimension d;
    const char* name;
  };
  static const Named names[] = {{dim::Length, "a length"},
                                {dim::Time, "a time"},
                                {dim::Rate, "a rate (shear rate, frequency)"},
                                {dim::Velocity, "a velocity"},
                                {dim::Acceleration, "an acceleration"},
                                {dim::Density, "a density"},
                                {dim::Viscosity, "a dynamic viscosity"},
                                {dim::KinematicViscosity, "a kinematic viscosity"},
                                {dim::Stress, "a stress or modulus (E, pressure)"},
                                {dim::Tension, "a membrane modulus or tension (G_S)"},
                                {dim::Energy, "an energy (bending stiffness k_b)"},
                                {dim::ForceDensity, "a force per volume"},
                                {dim::Force, "a force"},
                                {dim::Mass, "a mass"},
                                {dim::None, "dimensionless"}};
  for (const auto& n : names)
    if (n.d == d) return std::string(n.name) + (d == dim::None ? "" : " (" + symbol(d) + ")");
  return symbol(d);
}

std::string example_unit(Dimension d) {
  struct Example {
    Dimension d;
    const char* unit;
  };
  static const Example examples[] = {{dim::Length, "um"},
                                     {dim::Time, "s"},
                                     {dim::Rate, "1/s"},
                                     {dim::Velocity, "mm/s"},
                                     {dim::Acceleration, "m/s^2"},
                                     {dim::Density, "g/cm^3"},
                                     {dim::Viscosity, "cP"},
                                     {dim::KinematicViscosity, "m^2/s"},
                                     {dim::Stress, "dyn/cm^2"},
                                     {dim::Tension, "dyn/cm"},
                                     {dim::Energy, "dyn cm"},
                                     {dim::ForceDensity, "N/m^3"},
                                     {dim::Force, "N"},
                                     {dim::Mass, "g"}};
  for (const auto& e : examples)
    if (e.d == d) return e.unit;
  return "SI";
}

Quantity parse_quantity(const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double number = std::strtod(begin, &end);
  if (end == begin)
    throw std::invalid_argument("\"" + text +
                                "\" does not start with a number; write e.g. \"1000 1/s\"");
  if (!std::isfinite(number)) throw std::invalid_argument("\"" + text + "\" is not finite");
  std::string rest(end);
  // Tokens: words separated by blanks or '*', and one '/' that starts the denominator.
  Quantity q{number, dim::None};
  bool denominator = false, any = false;
  int below = 0;  // factors in the denominator
  std::string word;
  auto flush = [&] {
    if (word.empty()) return;
    Quantity f = factor(word, text);
    if (denominator) {
      ++below;
      q.si /= f.si;
      q.dim = sum(q.dim, scaled(f.dim, -1));
    } else {
      q.si *= f.si;
      q.dim = sum(q.dim, f.dim);
    }
    any = true;
    word.clear();
  };
  for (char ch : rest) {
    if (ch == ' ' || ch == '\t' || ch == '*') {
      flush();
    } else if (ch == '/') {
      flush();
      if (denominator)
        throw std::invalid_argument("\"" + text +
                                    "\" has two '/'; everything after one '/' is in the "
                                    "denominator (write \"kg/m s\" for kg/(m s))");
      denominator = true;  // "1000/s" and "1000 1/s" alike
    } else {
      word += ch;
    }
  }
  flush();
  if (!any)
    throw std::invalid_argument("\"" + text +
                                "\" has no unit; write a lattice-unit value as a plain number "
                                "(no quotes) or add a unit, e.g. \"7.8 um\"");
  if (denominator && below == 0) throw std::invalid_argument("\"" + text + "\": nothing after '/'");
  return q;
}

double Scales::unit_si(Dimension d) const {
  return std::pow(dx_m, d.length) * std::pow(mass_kg(), d.mass) * std::pow(dt_s, d.time);
}

}  // namespace lbfea::coupling::units
