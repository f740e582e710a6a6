#include "coupling_protocol/case/case_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <toml.hpp>

#include "coupling_protocol/units/lattice_units.hpp"

namespace lbfea::coupling {

namespace {

const char* type_name(ValueType t) {
  switch (t) {
    case ValueType::Integer:
      return "an integer";
    case ValueType::Real:
      return "a real number";
    case ValueType::Boolean:
      return "true or false";
    case ValueType::String:
      return "a string";
    case ValueType::RealArray:
      return "an array of real numbers";
    case ValueType::IntegerArray:
      return "an array of integers";
    case ValueType::StringArray:
      return "an array of strings";
  }
  return "?";
}

std::string format_real(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  // Shortest form that round-trips, so resolved files read like the input.
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) {
      s = buf;
      break;
    }
  }
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // keep it a TOML float
  if (s == "inf") s = "inf";
  return s;
}

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (ch == '\n') {
      out += "\\n";
      continue;
    }
    out += ch;
  }
  return out + "\"";
}

std::string format_value(const Value& v) {
  std::ostringstream os;
  switch (v.type) {
    case ValueType::Integer:
      os << v.integer;
      break;
    case ValueType::Real:
      os << format_real(v.real);
      break;
    case ValueType::Boolean:
      os << (v.boolean ? "true" : "false");
      break;
    case ValueType::String:
      os << quote(v.string);
      break;
    case ValueType::RealArray:
      os << '[';
      for (std::size_t i = 0; i < v.reals.size(); ++i)
        os << (i ? ", " : "") << format_real(v.reals[i]);
      os << ']';
      break;
    case ValueType::IntegerArray:
      os << '[';
      for (std::size_t i = 0; i < v.integers.size(); ++i) os << (i ? ", " : "") << v.integers[i];
      os << ']';
      break;
    case ValueType::StringArray:
      os << '[';
      for (std::size_t i = 0; i < v.strings.size(); ++i)
        os << (i ? ", " : "") << quote(v.strings[i]);
      os << ']';
      break;
  }
  return os.str();
}

/// A problem found while validating, sorted by line for the report.
struct Problem {
  std::size_t line = 0;
  std::string text;
};

std::string toml_kind(const toml::value& v) {
  if (v.is_integer()) return "an integer";
  if (v.is_floating()) return "a real number";
  if (v.is_boolean()) return "a boolean";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  if (v.is_table()) return "a table";
  return "a date/time";
}

std::string toml_text(const toml::value& v) {
  if (v.is_string()) return quote(v.as_string().str);
  if (v.is_floating()) return format_real(v.as_floating());
  if (v.is_array() && std::none_of(v.as_array().begin(), v.as_array().end(),
                                   [](const toml::value& e) { return e.is_table(); })) {
    std::string s = "[";  // on one line, whatever toml11 would wrap
    for (std::size_t i = 0; i < v.as_array().size(); ++i)
      s += (i ? ", " : "") + toml_text(v.as_array()[i]);
    return s + "]";
  }
  std::ostringstream os;
  os << v;
  std::string s = os.str();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

/// Converts a TOML value to `t`, or returns an explanation of the mismatch.
std::optional<Value> convert(const toml::value& v, ValueType t, std::string& why) {
  Value out;
  out.type = t;
  auto number = [&](const toml::value& e, double& d) {
    if (e.is_floating()) {
      d = e.as_floating();
      return true;
    }
    if (e.is_integer()) {
      d = static_cast<double>(e.as_integer());
      return true;
    }
    return false;
  };
  switch (t) {
    case ValueType::Integer:
      if (v.is_integer()) {
        out.integer = v.as_integer();
        return out;
      }
      break;
    case ValueType::Real:
      if (number(v, out.real)) return out;
      break;
    case ValueType::Boolean:
      if (v.is_boolean()) {
        out.boolean = v.as_boolean();
        return out;
      }
      break;
    case ValueType::String:
      if (v.is_string()) {
        out.string = v.as_string().str;
        return out;
      }
      break;
    case ValueType::RealArray:
      if (v.is_array()) {
        for (const auto& e : v.as_array()) {
          double d;
          if (!number(e, d)) {
            why = "has an element that is " + toml_kind(e) + ", not a number";
            return std::nullopt;
          }
          out.reals.push_back(d);
        }
        return out;
      }
      break;
    case ValueType::IntegerArray:
      if (v.is_array()) {
        for (const auto& e : v.as_array()) {
          if (!e.is_integer()) {
            why = "has an element that is " + toml_kind(e) + ", not an integer";
            return std::nullopt;
          }
          out.integers.push_back(e.as_integer());
        }
        return out;
      }
      break;
    case ValueType::StringArray:
      if (v.is_array()) {
        for (const auto& e : v.as_array()) {
          if (!e.is_string()) {
            why = "has an element that is " + toml_kind(e) + ", not a string";
            return std::nullopt;
          }
          out.strings.push_back(e.as_string().str);
        }
        return out;
      }
      break;
  }
  why = "is " + toml_kind(v) + "; expected " + type_name(t);
  return std::nullopt;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string cur;
  for (char ch : s) {
    if (ch == sep) {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  parts.push_back(cur);
  return parts;
}

struct Override {
  std::string text;     // as given: "fluid.tau=0.9" or "solid.type[1].l_fea=3"
  std::string section;  // "fluid"
  long index = -1;      // entry of a repeated section; -1 = every entry (or a plain section)
  std::string key;      // "tau"
  std::string raw;      // "0.9"
  bool used = false;
  std::string where;  // for a value derived from [units] (fluid.tau from units.dt): what cites it
};

/// A TOML value as text, its floats written shortest-round-trip (what lattice_value returns).
std::string value_text(const toml::value& v) {
  if (v.is_floating()) return format_real(v.as_floating());
  if (v.is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.as_array().size(); ++i)
      s += (i ? ", " : "") + value_text(v.as_array()[i]);
    return s + "]";
  }
  return toml::format(v);
}

/// Replaces every string of `v` (or of its elements) that parses as a quantity by its lattice
/// value. A string that does not parse stays (the key's owner reports it).
toml::value to_lattice_loosely(const toml::value& v, const units::Scales& sc) {
  if (v.is_string()) {
    try {
      return toml::value(sc.to_lattice(units::parse_quantity(v.as_string().str)));
    } catch (const std::invalid_argument&) {
      return v;
    }
  }
  if (v.is_array()) {
    toml::array out;
    for (const auto& e : v.as_array()) out.push_back(to_lattice_loosely(e, sc));
    return toml::value(out);
  }
  return v;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// KeySpec

namespace {
Value make(ValueType t) {
  Value v;
  v.type = t;
  return v;
}
}  // namespace

KeySpec& KeySpec::def(double v) {
  auto x = make(ValueType::Real);
  x.real = v;
  default_ = x;
  return *this;
}
KeySpec& KeySpec::def(std::int64_t v) {
  if (type_ == ValueType::Real) return def(static_cast<double>(v));
  auto x = make(ValueType::Integer);
  x.integer = v;
  default_ = x;
  return *this;
}
KeySpec& KeySpec::def(bool v) {
  auto x = make(ValueType::Boolean);
  x.boolean = v;
  default_ = x;
  return *this;
}
KeySpec& KeySpec::def(std::string v) {
  auto x = make(ValueType::String);
  x.string = std::move(v);
  default_ = x;
  return *this;
}
KeySpec& KeySpec::def(std::vector<double> v) {
  auto x = make(ValueType::RealArray);
  x.reals = std::move(v);
  default_ = x;
  return *this;
}
KeySpec& KeySpec::def(std::vector<std::int64_t> v) {
  auto x = make(ValueType::IntegerArray);
  x.integers = std::move(v);
  default_ = x;
  return *this;
}
KeySpec& KeySpec::def(std::vector<std::string> v) {
  auto x = make(ValueType::StringArray);
  x.strings = std::move(v);
  default_ = x;
  return *this;
}
KeySpec& KeySpec::greater_than(double lo, std::string why) {
  lo_ = lo;
  lo_strict_ = true;
  lo_why_ = std::move(why);
  return *this;
}
KeySpec& KeySpec::at_least(double lo, std::string why) {
  lo_ = lo;
  lo_strict_ = false;
  lo_why_ = std::move(why);
  return *this;
}
KeySpec& KeySpec::less_than(double hi, std::string why) {
  hi_ = hi;
  hi_strict_ = true;
  hi_why_ = std::move(why);
  return *this;
}
KeySpec& KeySpec::at_most(double hi, std::string why) {
  hi_ = hi;
  hi_strict_ = false;
  hi_why_ = std::move(why);
  return *this;
}
KeySpec& KeySpec::choices(std::vector<std::string> allowed) {
  choices_ = std::move(allowed);
  return *this;
}
KeySpec& KeySpec::length(std::size_t n) {
  length_ = n;
  return *this;
}
KeySpec& KeySpec::help(std::string text) {
  help_ = std::move(text);
  return *this;
}
KeySpec& KeySpec::dimension(units::Dimension d) {
  dimension_ = d;
  return *this;
}

std::string KeySpec::allowed() const {
  std::string s = type_name(type_);
  if (length_) s += " of length " + std::to_string(*length_);
  if (lo_) s += std::string(lo_strict_ ? " > " : " >= ") + format_real(*lo_);
  if (lo_ && hi_) s += " and";
  if (hi_) s += std::string(hi_strict_ ? " < " : " <= ") + format_real(*hi_);
  if (!choices_.empty()) {
    s += ", one of";
    for (std::size_t i = 0; i < choices_.size(); ++i) s += (i ? ", " : " ") + quote(choices_[i]);
  }
  if (dimension_)
    s += " (lattice units), or with physical [units] " + units::describe(*dimension_) +
         " as a string with a unit, e.g. \"1 " + units::example_unit(*dimension_) + "\"";
  return s;
}

std::string KeySpec::check(const Value& v) const {
  std::vector<double> numbers;
  if (v.type == ValueType::Integer) numbers.push_back(static_cast<double>(v.integer));
  if (v.type == ValueType::Real) numbers.push_back(v.real);
  if (v.type == ValueType::RealArray) numbers = v.reals;
  if (v.type == ValueType::IntegerArray)
    for (auto i : v.integers) numbers.push_back(static_cast<double>(i));
  if (length_) {
    std::size_t n = v.type == ValueType::RealArray      ? v.reals.size()
                    : v.type == ValueType::IntegerArray ? v.integers.size()
                                                        : v.strings.size();
    if (n != *length_)
      return "has " + std::to_string(n) + " elements; " + std::to_string(*length_) + " are needed";
  }
  for (double d : numbers) {
    if (!std::isfinite(d)) return "must be finite";
    if (lo_ && (lo_strict_ ? !(d > *lo_) : !(d >= *lo_)))
      return std::string("must be ") + (lo_strict_ ? "> " : ">= ") + format_real(*lo_) +
             (lo_why_.empty() ? "" : " (" + lo_why_ + ")");
    if (hi_ && (hi_strict_ ? !(d < *hi_) : !(d <= *hi_)))
      return std::string("must be ") + (hi_strict_ ? "< " : "<= ") + format_real(*hi_) +
             (hi_why_.empty() ? "" : " (" + hi_why_ + ")");
  }
  std::vector<std::string> words;
  if (v.type == ValueType::String) words.push_back(v.string);
  if (v.type == ValueType::StringArray) words = v.strings;
  if (!choices_.empty()) {
    for (const auto& w : words) {
      if (std::find(choices_.begin(), choices_.end(), w) == choices_.end()) {
        std::string s = "is not allowed; use one of";
        for (std::size_t i = 0; i < choices_.size(); ++i)
          s += (i ? ", " : " ") + quote(choices_[i]);
        auto guess = closest(w, choices_);
        if (!guess.empty()) s += " (did you mean " + quote(guess) + "?)";
        return s;
      }
    }
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
// SectionSchema / Schema

KeySpec& SectionSchema::add(const std::string& key, ValueType t) {
  for (auto& k : keys_)
    if (k.name() == key) return k;  // re-declaring a key refines it
  keys_.emplace_back(key, t);
  return keys_.back();
}
KeySpec& SectionSchema::integer(const std::string& key) {
  return add(key, ValueType::Integer);
}
KeySpec& SectionSchema::real(const std::string& key) {
  return add(key, ValueType::Real);
}
KeySpec& SectionSchema::boolean(const std::string& key) {
  return add(key, ValueType::Boolean);
}
KeySpec& SectionSchema::string(const std::string& key) {
  return add(key, ValueType::String);
}
KeySpec& SectionSchema::reals(const std::string& key) {
  return add(key, ValueType::RealArray);
}
KeySpec& SectionSchema::integers(const std::string& key) {
  return add(key, ValueType::IntegerArray);
}
KeySpec& SectionSchema::strings(const std::string& key) {
  return add(key, ValueType::StringArray);
}

const KeySpec* SectionSchema::find(const std::string& key) const {
  for (const auto& k : keys_)
    if (k.name() == key) return &k;
  return nullptr;
}

Schema Schema::with_common_sections() {
  Schema s;
  auto& run = s.section("run", "how long the run lasts and how it reports");
  run.integer("steps").required().at_least(0).help(
      "number of lattice (or solid) time steps to run");
  run.real("status_interval_s").def(3.0).greater_than(0).help("seconds between status lines");
  run.integer("checkpoint_steps")
      .def(0)
      .at_least(0)
      .help(
          "coupled runs: steps between checkpoints (a multiple of coupling.solid_substeps); 0 = "
          "none by steps");
  run.real("checkpoint_minutes")
      .def(15.0)
      .at_least(0)
      .help(
          "coupled runs: minutes of wall time between checkpoints; 0 = none by time (a run "
          "also checkpoints at its end and on SIGINT/SIGTERM)");
  // Common sections with every key defaulted are always present (absent from a file = defaults).
  auto& out = s.section("output", "what is written into the run folder");
  out.integer("interval")
      .def(0)
      .at_least(0)
      .help("steps between field outputs; 0 = final state only");
  auto& units = s.section(
      "units",
      "physical scales (docs/units.md): values with units are converted to lattice units, the "
      "solvers' units");
  units.real("dx_m").def(1.0).greater_than(0).help(
      "metres per lattice spacing (reporting; derived from dx or reference_length when given)");
  units.real("dt_s").def(1.0).greater_than(0).help(
      "seconds per lattice time step (reporting; derived from viscosity or dt when given)");
  units.real("rho_kg_m3")
      .def(1.0)
      .greater_than(0)
      .help("kg/m^3 per lattice density unit (reporting; derived from density when physical)");
  units.string("dx").def("").help(
      "physical lattice spacing, e.g. \"0.325 um\"; with viscosity or dt it makes the case "
      "physical: any dimensioned key may then be written with a unit");
  units.string("reference_length")
      .def("")
      .help("instead of dx: a physical length, e.g. the cell diameter \"7.8 um\" ...");
  units.real("reference_lattice_length")
      .def(0.0)
      .at_least(0.0)
      .help("... and the lattice units it spans, e.g. 24: dx = reference_length / this");
  units.string("viscosity")
      .def("")
      .help(
          "the suspending fluid's dynamic viscosity mu, e.g. \"1.2 cP\"; with fluid.tau it fixes "
          "dt "
          "= (tau - 1/2)/3 dx^2 rho / mu");
  units.string("density")
      .def("1.025 g/cm^3")
      .help(
          "the suspending fluid's density rho (lattice density 1); default plasma's 1.025 g/cm^3");
  units.string("dt").def("").help(
      "instead of fluid.tau: the physical time step; tau = 1/2 + 3 (mu / rho) dt / dx^2");
  units.real("max_mach")
      .def(0.1)
      .greater_than(0.0)
      .help(
          "physical cases: largest Mach number max|u_boundary| / c_s accepted (compressibility "
          "error ~ Ma^2)");
  return s;
}

SectionSchema& Schema::section(const std::string& name, const std::string& help) {
  for (auto& s : sections_)
    if (s.name() == name) return s;
  sections_.emplace_back(name, help);
  return sections_.back();
}

Schema& Schema::foreign(const std::string& top_level_name) {
  if (std::find(foreign_.begin(), foreign_.end(), top_level_name) == foreign_.end())
    foreign_.push_back(top_level_name);
  return *this;
}

const SectionSchema* Schema::find(const std::string& name) const {
  for (const auto& s : sections_)
    if (s.name() == name) return &s;
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// CaseTable

const CaseTable::Entry& CaseTable::entry(const std::string& key, ValueType t) const {
  auto it = entries_.find(key);
  // Asking for an undeclared key, or with the wrong type, is our bug, not the user's.
  if (it == entries_.end())
    throw std::logic_error("case key " + section_ + "." + key + " is not in the schema");
  if (it->second.value.type != t)
    throw std::logic_error("case key " + section_ + "." + key + " read with the wrong type");
  return it->second;
}
std::int64_t CaseTable::integer(const std::string& key) const {
  return entry(key, ValueType::Integer).value.integer;
}
double CaseTable::real(const std::string& key) const {
  return entry(key, ValueType::Real).value.real;
}
bool CaseTable::boolean(const std::string& key) const {
  return entry(key, ValueType::Boolean).value.boolean;
}
const std::string& CaseTable::string(const std::string& key) const {
  return entry(key, ValueType::String).value.string;
}
const std::vector<double>& CaseTable::reals(const std::string& key) const {
  return entry(key, ValueType::RealArray).value.reals;
}
const std::vector<std::int64_t>& CaseTable::integers(const std::string& key) const {
  return entry(key, ValueType::IntegerArray).value.integers;
}
const std::string& CaseTable::physical(const std::string& key) const {
  auto it = entries_.find(key);
  if (it == entries_.end())
    throw std::logic_error("case key " + section_ + "." + key + " is not in the schema");
  return it->second.physical;
}
const std::vector<std::string>& CaseTable::strings(const std::string& key) const {
  return entry(key, ValueType::StringArray).value.strings;
}

bool CaseTable::given(const std::string& key) const {
  auto it = entries_.find(key);
  return it != entries_.end() && it->second.given;
}

std::string CaseTable::where(const std::string& key) const {
  auto it = entries_.find(key);
  return it == entries_.end() ? std::string("?") : it->second.where;
}

void CaseTable::fail(const std::string& key, const std::string& message) const {
  auto it = entries_.find(key);
  std::string value = it == entries_.end() ? "?" : format_value(it->second.value);
  throw InputError(where(key) + ": " + section_ + "." + key + " = " + value + " " + message);
}

// ---------------------------------------------------------------------------------------------
// Case

bool Case::has(const std::string& section) const {
  return tables_.count(section) > 0 || repeated_.count(section) > 0;
}

const CaseTable& Case::table(const std::string& section) const {
  auto it = tables_.find(section);
  if (it == tables_.end())
    throw std::logic_error("case section [" + section + "] is absent; check Case::has first");
  return it->second;
}

const std::vector<CaseTable>& Case::tables(const std::string& repeated_section) const {
  static const std::vector<CaseTable> none;
  auto it = repeated_.find(repeated_section);
  return it == repeated_.end() ? none : it->second;
}

bool Case::file_has_top_level(const std::string& name) const {
  return std::find(top_level_.begin(), top_level_.end(), name) != top_level_.end();
}

std::uint64_t Case::hash() const {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : resolved_) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

Case Case::load(const std::filesystem::path& path, const Schema& schema,
                const std::vector<std::string>& overrides) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(file + ": no such case file; give the path of a .toml case (see cases/)");

  toml::value root;
  try {
    root = toml::parse(file);
  } catch (const toml::syntax_error& e) {
    throw InputError(file + ": not valid TOML:\n" + std::string(e.what()));
  } catch (const std::exception& e) {
    throw InputError(file + ": cannot be read: " + e.what());
  }

  std::vector<Problem> problems;
  auto line_of = [](const toml::value& v) -> std::size_t { return v.location().line(); };
  auto here = [&](std::size_t line) { return file + ":" + std::to_string(line); };

  // Parse overrides: section.key=value, value in TOML syntax (bare words allowed for strings).
  std::vector<Override> ovs;
  for (const auto& text : overrides) {
    Override o;
    o.text = text;
    auto eq = text.find('=');
    auto dot = text.rfind('.', eq);
    if (eq == std::string::npos || dot == std::string::npos || dot == 0 || eq == dot + 1) {
      problems.push_back(
          {0, "--set " + text + ": expected section.key=value, e.g. --set fluid.tau=0.9"});
      continue;
    }
    o.section = text.substr(0, dot);
    o.key = text.substr(dot + 1, eq - dot - 1);
    o.raw = text.substr(eq + 1);
    // "section[i]" picks one entry of a repeated section ([[section]]), counted from 0.
    if (!o.section.empty() && o.section.back() == ']') {
      auto open = o.section.rfind('[');
      std::string digits =
          open == std::string::npos ? "" : o.section.substr(open + 1, o.section.size() - open - 2);
      if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) {
        problems.push_back(
            {0, "--set " + text + ": expected section[index].key=value with index 0, 1, ..."});
        continue;
      }
      o.index = std::stol(digits);
      o.section = o.section.substr(0, open);
    }
    ovs.push_back(o);
  }

  std::vector<std::string> owned_top;
  for (const auto& s : schema.sections()) owned_top.push_back(split(s.name(), '.')[0]);
  std::vector<std::string> known_top = owned_top;
  for (const auto& f : schema.foreign_sections()) known_top.push_back(f);
  std::sort(known_top.begin(), known_top.end());
  known_top.erase(std::unique(known_top.begin(), known_top.end()), known_top.end());

  Case result;
  result.path_ = path;
  // Foreign plain sections' values, converted to lattice units once the scales are known.
  std::vector<std::pair<std::string, toml::value>> foreign_raw;

  // Top-level names: only tables (sections) are allowed, each known.
  if (!root.is_table())
    throw InputError(file + ": a case file must be a TOML document of sections");
  for (const auto& [name, v] : root.as_table()) {
    result.top_level_.push_back(name);
    // A foreign plain section's scalar and array values, as TOML text, for the peer's scales.
    if (v.is_table() &&
        std::find(schema.foreign_sections().begin(), schema.foreign_sections().end(), name) !=
            schema.foreign_sections().end())
      for (const auto& [key, value] : v.as_table())
        if (!value.is_table() &&
            !(value.is_array() && !value.as_array().empty() && value.as_array()[0].is_table()))
          foreign_raw.emplace_back(name + "." + key, value);
    if (!v.is_table() &&
        !(v.is_array() && !v.as_array().empty() && v.as_array().front().is_table())) {
      problems.push_back(
          {line_of(v), here(line_of(v)) + ": " + name + " = " + toml_text(v) +
                           " is outside any section; put it under a [section] header"});
      continue;
    }
    if (std::find(known_top.begin(), known_top.end(), name) == known_top.end()) {
      std::string msg = here(line_of(v)) + ": unknown section [" + name + "]";
      auto guess = closest(name, known_top);
      if (!guess.empty())
        msg += " (did you mean [" + guess + "]?)";
      else {
        msg += "; known sections:";
        for (const auto& k : known_top) msg += " [" + k + "]";
      }
      problems.push_back({line_of(v), msg});
    }
  }

  // Finds the TOML table for a dotted section name, or null.
  auto find_table = [&](const std::string& dotted) -> const toml::value* {
    const toml::value* cur = &root;
    for (const auto& part : split(dotted, '.')) {
      if (!cur->is_table()) return nullptr;
      const auto& t = cur->as_table();
      auto it = t.find(part);
      if (it == t.end()) return nullptr;
      cur = &it->second;
    }
    return cur;
  };

  // The scales of [units] (resolved before any other section is validated, below).
  units::Scales scales;
  // A dimensioned key given as a string with a unit (or an array with such strings): the value in
  // lattice units, or nullopt with `why`; `physical` gets the input's text. Values without strings
  // pass unchanged.
  auto from_physical = [&](const toml::value& v, const KeySpec& k, const std::string& dotted,
                           std::string& why, std::string& physical) -> std::optional<toml::value> {
    const bool has_string =
        v.is_string() || (v.is_array() && std::any_of(v.as_array().begin(), v.as_array().end(),
                                                      [](const auto& e) { return e.is_string(); }));
    if (!k.dimension() || !has_string) return v;
    const units::Dimension want = *k.dimension();
    const std::string example = "\"1 " + units::example_unit(want) + "\"";
    if (!scales.physical) {
      why =
          "has a unit but [units] sets no physical scale; give units.dx (or "
          "units.reference_length) with units.viscosity (or units.dt), or write " +
          dotted + " in lattice units as a plain number";
      return std::nullopt;
    }
    auto one = [&](const toml::value& e) -> std::optional<toml::value> {
      if (!e.is_string()) return e;
      units::Quantity q;
      try {
        q = units::parse_quantity(e.as_string().str);
      } catch (const std::invalid_argument& ex) {
        why = std::string("is not a value with a unit: ") + ex.what();
        return std::nullopt;
      }
      if (!(q.dim == want)) {
        why = "is " + units::describe(q.dim) + ", but " + dotted + " is " + units::describe(want) +
              "; write it in " + units::example_unit(want) + ", e.g. " + example;
        return std::nullopt;
      }
      return toml::value(scales.to_lattice(q));
    };
    physical = toml_text(v);
    if (v.is_string()) return one(v);
    toml::array out;
    for (const auto& e : v.as_array()) {
      auto c = one(e);
      if (!c) return std::nullopt;
      out.push_back(*c);
    }
    return toml::value(out);
  };

  // `entry` is the index within a repeated section, -1 for a plain one.
  auto validate_table = [&](const SectionSchema& spec, const toml::value* tv,
                            std::size_t header_line, long entry) {
    CaseTable table;
    table.section_ = spec.name();
    // Unknown keys in the file's table (sub-sections of this one are allowed).
    if (tv != nullptr) {
      for (const auto& [key, v] : tv->as_table()) {
        if (spec.find(key)) continue;
        if (schema.find(spec.name() + "." + key)) continue;
        std::vector<std::string> candidates;
        for (const auto& k : spec.keys()) candidates.push_back(k.name());
        for (const auto& s : schema.sections()) {
          if (s.name().rfind(spec.name() + ".", 0) == 0) {
            auto rest = s.name().substr(spec.name().size() + 1);
            if (rest.find('.') == std::string::npos) candidates.push_back(rest);
          }
        }
        std::string msg = here(line_of(v)) + ": unknown key " + spec.name() + "." + key;
        auto guess = closest(key, candidates);
        if (!guess.empty())
          msg += " (did you mean " + spec.name() + "." + guess + "?)";
        else {
          msg += "; keys of [" + spec.name() + "]:";
          for (const auto& c : candidates) msg += " " + c;
        }
        problems.push_back({line_of(v), msg});
      }
    }
    for (const auto& k : spec.keys()) {
      CaseTable::Entry e;
      const toml::value* given = nullptr;
      if (tv != nullptr) {
        const auto& t = tv->as_table();
        auto it = t.find(k.name());
        if (it != t.end()) given = &it->second;
      }
      const Override* ov = nullptr;
      for (auto& o : ovs) {
        if (o.section != spec.name() || o.key != k.name()) continue;
        if (entry < 0 ? o.index >= 0 : (o.index >= 0 && o.index != entry)) continue;
        o.used = true;
        ov = &o;
      }
      std::string why;
      std::size_t line = 0;
      std::optional<Value> value;
      std::string shown;
      const std::string dotted = spec.name() + "." + k.name();
      if (ov != nullptr) {
        e.where = ov->where.empty() ? "--set " + ov->text : ov->where;
        toml::value parsed;
        bool ok = false;
        try {
          std::istringstream is("v = " + ov->raw);
          parsed = toml::parse(is, "--set").as_table().at("v");
          ok = true;
        } catch (const std::exception&) {
          ok = false;
        }
        if (!ok && (k.type() == ValueType::String || k.dimension())) {
          parsed = toml::value(ov->raw);  // a bare word for a string key, or a value with a unit
          ok = true;
        }
        if (!ok) {
          problems.push_back({0, e.where + ": " + ov->raw + " is not a TOML value; " + spec.name() +
                                     "." + k.name() + " must be " + k.allowed()});
          continue;
        }
        shown = toml_text(parsed);
        if (auto lattice = from_physical(parsed, k, dotted, why, e.physical))
          value = convert(*lattice, k.type(), why);
      } else if (given != nullptr) {
        line = line_of(*given);
        e.where = here(line);
        shown = toml_text(*given);
        if (auto lattice = from_physical(*given, k, dotted, why, e.physical))
          value = convert(*lattice, k.type(), why);
      } else if (k.default_value()) {
        e.where = file + " (default)";
        value = *k.default_value();
        shown = format_value(*value);
      } else {
        std::string where_s = header_line ? here(header_line) : file;
        problems.push_back(
            {header_line, where_s + ": " + spec.name() + "." + k.name() + " is required: give " +
                              k.allowed() +
                              (k.help_text().empty() ? "" : " (" + k.help_text() + ")")});
        continue;
      }
      if (!value) {
        problems.push_back(
            {line, e.where + ": " + spec.name() + "." + k.name() + " = " + shown + " " + why});
        continue;
      }
      auto bad = k.check(*value);
      if (!bad.empty()) {
        problems.push_back({line, e.where + ": " + spec.name() + "." + k.name() + " = " + shown +
                                      " " + bad + "; allowed: " + k.allowed()});
        continue;
      }
      e.value = *value;
      e.given = ov != nullptr || given != nullptr;
      table.entries_[k.name()] = e;
      table.order_.push_back(k.name());
    }
    return table;
  };

  std::ostringstream resolved;
  resolved << "# Resolved case: " << file
           << "\n# Every key with the value this run used (defaults filled in).\n";
  auto emit = [&](const SectionSchema& spec, const CaseTable& t, bool repeated) {
    resolved << "\n" << (repeated ? "[[" : "[") << spec.name() << (repeated ? "]]" : "]");
    if (!spec.help().empty()) resolved << "  # " << spec.help();
    resolved << "\n";
    for (const auto& name : t.order_) {
      const auto& e = t.entries_.at(name);
      resolved << name << " = " << format_value(e.value);
      const auto* k = spec.find(name);
      std::string comment;
      if (!e.physical.empty()) comment = "from " + e.physical;
      if (k && !k->help_text().empty()) comment += (comment.empty() ? "" : "; ") + k->help_text();
      if (!comment.empty()) resolved << "  # " << comment;
      resolved << "\n";
    }
    result.section_ends_.emplace_back(spec.name(), std::size_t(resolved.tellp()));
  };

  // The scales from [units]: the physical ones (dx or reference_length, viscosity and/or dt,
  // density) when any is given, else dx_m, dt_s, rho_kg_m3 as they are (reporting only).
  // docs/units.md has the relations.
  std::vector<std::string> units_notes;
  auto resolve_scales = [&](CaseTable& u) {
    bool bad = false;
    auto fail = [&](const std::string& key, const std::string& text) {
      problems.push_back({0, u.where(key) + ": " + text});
      bad = true;
    };
    auto quantity = [&](const char* key, units::Dimension want) -> std::optional<units::Quantity> {
      const std::string& v = u.string(key);
      if (v.empty()) return std::nullopt;
      try {
        auto q = units::parse_quantity(v);
        if (q.dim == want) return q;
        fail(key, std::string("units.") + key + " = " + quote(v) + " is " + units::describe(q.dim) +
                      "; it must be " + units::describe(want) + ", e.g. \"1 " +
                      units::example_unit(want) + "\"");
      } catch (const std::invalid_argument& e) {
        fail(key, std::string("units.") + key + " = " + quote(v) +
                      " is not a value with a unit: " + e.what());
      }
      return std::nullopt;
    };
    const auto dx_q = quantity("dx", units::dim::Length);
    const auto ref_q = quantity("reference_length", units::dim::Length);
    const auto mu_q = quantity("viscosity", units::dim::Viscosity);
    const auto rho_q = quantity("density", units::dim::Density);
    const auto dt_q = quantity("dt", units::dim::Time);
    const bool any = !u.string("dx").empty() || !u.string("reference_length").empty() ||
                     !u.string("viscosity").empty() || !u.string("dt").empty() ||
                     u.real("reference_lattice_length") > 0.0;
    if (!any) {
      scales = {u.real("dx_m"), u.real("dt_s"), u.real("rho_kg_m3"), false};
      return;
    }
    if (bad) return;
    const double ref_n = u.real("reference_lattice_length");
    if (dx_q && ref_q)
      fail("reference_length",
           "units.dx and units.reference_length both set the length scale; give one of them");
    if (ref_q && !(ref_n > 0.0))
      fail("reference_length", "units.reference_length = " + quote(u.string("reference_length")) +
                                   " needs units.reference_lattice_length, the lattice units it "
                                   "spans (e.g. 24 for a 7.8 um cell)");
    if (!ref_q && ref_n > 0.0)
      fail("reference_lattice_length",
           "units.reference_lattice_length = " + format_real(ref_n) +
               " needs units.reference_length, the physical length it spans (e.g. \"7.8 um\")");
    if (!dx_q && !ref_q && !bad)
      fail(mu_q ? "viscosity" : "dt",
           "physical [units] need a length scale: give units.dx (e.g. \"0.325 um\") or "
           "units.reference_length with units.reference_lattice_length");
    if (dx_q && !mu_q && !dt_q)
      fail("dx", "units.dx = " + quote(u.string("dx")) +
                     " sets a length but no time scale; add units.viscosity (the suspending "
                     "fluid's dynamic viscosity, with fluid.tau) or units.dt");
    if (ref_q && !mu_q && !dt_q)
      fail("reference_length",
           "units.reference_length sets a length but no time scale; add "
           "units.viscosity (with fluid.tau) or units.dt");
    if (!rho_q && !bad)
      fail("density", "physical [units] need the fluid's density, e.g. \"1.025 g/cm^3\"");
    if (bad) return;
    const double dx = dx_q ? dx_q->si : ref_q->si / ref_n;
    const double rho = rho_q->si;
    const double nu_si = mu_q ? mu_q->si / rho : 0.0;  // kinematic, m^2/s
    // fluid.tau as the fluid will see it: --set, the file, or the fluid's default.
    double tau = units::fluid_defaults::tau;
    std::string tau_where;
    for (const auto& o : ovs)
      if (o.section == "fluid" && o.key == "tau" && o.index < 0) {
        try {
          std::istringstream is("v = " + o.raw);
          const auto v = toml::parse(is, "--set").as_table().at("v");
          if (v.is_floating() || v.is_integer()) {
            tau = v.is_floating() ? v.as_floating() : double(v.as_integer());
            tau_where = "--set " + o.text;
          }
        } catch (const std::exception&) {
        }
      }
    if (tau_where.empty())
      if (const toml::value* f = find_table("fluid"); f && f->is_table()) {
        auto it = f->as_table().find("tau");
        if (it != f->as_table().end() && (it->second.is_floating() || it->second.is_integer())) {
          tau =
              it->second.is_floating() ? it->second.as_floating() : double(it->second.as_integer());
          tau_where = here(line_of(it->second));
        }
      }
    const bool has_fluid = find_table("fluid") != nullptr;
    double dt = 0.0;
    if (dt_q && mu_q) {
      // dt fixes tau: nu_lattice = nu dt / dx^2.
      dt = dt_q->si;
      const double tau_dt = units::relaxation_time(nu_si * dt / (dx * dx));
      if (!(tau_dt > 0.5)) {
        fail("dt", "units.dt = " + quote(u.string("dt")) +
                       " with units.viscosity and dx = " + format_real(dx) +
                       " m gives fluid.tau = 1/2 + 3 (mu/rho) dt / dx^2 = " + format_real(tau_dt) +
                       ", not above 1/2 (no positive lattice viscosity); give a larger units.dt "
                       "or a smaller dx");
        return;
      }
      if (!tau_where.empty()) {
        if (std::abs(tau - tau_dt) > 1e-9 * tau_dt)
          fail("dt", "units.dt = " + quote(u.string("dt")) +
                         " gives fluid.tau = " + format_real(tau_dt) + " but " + tau_where +
                         " sets fluid.tau = " + format_real(tau) +
                         "; give units.dt or fluid.tau, not both");
      } else if (has_fluid) {
        Override o;
        o.section = "fluid";
        o.key = "tau";
        o.raw = format_real(tau_dt);
        o.text = "fluid.tau=" + o.raw;
        o.where = u.where("dt") + " (fluid.tau derived from units.dt)";
        ovs.push_back(o);
      }
      tau = tau_dt;
    } else if (mu_q) {
      // tau fixes dt: dt = nu_lattice(tau) dx^2 / nu.
      if (!(tau > 0.5)) {
        fail("viscosity", "units.viscosity = " + quote(u.string("viscosity")) +
                              " fixes dt = (tau - 1/2)/3 dx^2 rho / mu, which needs fluid.tau > "
                              "1/2, but " +
                              (tau_where.empty() ? "the default" : tau_where) +
                              " gives tau = " + format_real(tau) + "; raise fluid.tau");
        return;
      }
      dt = units::kinematic_viscosity(tau) * dx * dx / nu_si;
    } else {
      dt = dt_q->si;
    }
    // The reporting keys: derived unless given, and then they must agree.
    for (auto [key, value] :
         {std::pair{"dx_m", dx}, std::pair{"dt_s", dt}, std::pair{"rho_kg_m3", rho}}) {
      auto& e = u.entries_.at(key);
      if (e.given && std::abs(e.value.real - value) > 1e-9 * value) {
        fail(key, std::string("units.") + key + " = " + format_real(e.value.real) +
                      " disagrees with the physical [units], which give " + format_real(value) +
                      "; remove units." + key + " or make the two agree");
        continue;
      }
      e.value.real = value;
      if (!e.given) e.where = file + " (derived from the physical [units])";
      e.given = true;
    }
    if (bad) return;
    scales = {dx, dt, rho, true};
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "physical scales: dx = %.6g m, dt = %.6g s, mass unit rho dx^3 = %.6g kg "
                  "(rho = %.6g kg/m^3); velocity unit dx/dt = %.6g m/s",
                  dx, dt, scales.mass_kg(), rho, dx / dt);
    units_notes.push_back(buf);
    if (has_fluid) {
      const double nu_lat = units::kinematic_viscosity(tau);
      std::snprintf(buf, sizeof buf,
                    "fluid: tau = %.6g, nu = (tau - 1/2)/3 = %.6g lattice = %.6g m^2/s, mu = %.6g "
                    "Pa s = %.6g cP",
                    tau, nu_lat, nu_lat * dx * dx / dt, rho * nu_lat * dx * dx / dt,
                    1e3 * rho * nu_lat * dx * dx / dt);
      units_notes.push_back(buf);
    }
  };

  // [units] first: its scales convert the other sections' values with units.
  std::optional<CaseTable> units_table;
  if (const SectionSchema* us = schema.find("units")) {
    const toml::value* tv = find_table("units");
    if (tv == nullptr || tv->is_table()) {
      units_table = validate_table(*us, tv, tv ? line_of(*tv) : 0, -1);
      resolve_scales(*units_table);
    }
  }

  for (const auto& spec : schema.sections()) {
    const toml::value* tv = find_table(spec.name());
    bool overridden = std::any_of(ovs.begin(), ovs.end(),
                                  [&](const Override& o) { return o.section == spec.name(); });
    if (spec.is_repeated()) {
      if (tv == nullptr) continue;
      if (!tv->is_array()) {
        problems.push_back({line_of(*tv), here(line_of(*tv)) + ": " + spec.name() +
                                              " must be an array of tables: write [[" +
                                              spec.name() + "]]"});
        continue;
      }
      std::vector<CaseTable> entries;
      long entry = 0;
      for (const auto& item : tv->as_array()) {
        if (!item.is_table()) {
          problems.push_back({line_of(item), here(line_of(item)) + ": each [[" + spec.name() +
                                                 "]] must be a table"});
          continue;
        }
        entries.push_back(validate_table(spec, &item, line_of(item), entry++));
        emit(spec, entries.back(), true);
      }
      result.repeated_[spec.name()] = std::move(entries);
      continue;
    }
    if (tv != nullptr && !tv->is_table()) {
      problems.push_back({line_of(*tv), here(line_of(*tv)) + ": " + spec.name() + " = " +
                                            toml_text(*tv) + " must be a section: write [" +
                                            spec.name() + "]"});
      continue;
    }
    if (units_table && spec.name() == "units") {
      emit(spec, *units_table, false);
      if (!units_notes.empty()) {
        for (const auto& n : units_notes) resolved << "# " << n << "\n";
        result.section_ends_.back().second = std::size_t(resolved.tellp());
      }
      result.tables_[spec.name()] = std::move(*units_table);
      continue;
    }
    if (tv == nullptr && !spec.is_required() && !overridden) continue;
    if (tv == nullptr && spec.is_required()) {
      bool all_defaulted =
          std::all_of(spec.keys().begin(), spec.keys().end(),
                      [](const KeySpec& k) { return k.default_value().has_value(); });
      if (!all_defaulted && !overridden) {
        problems.push_back({0, file + ": section [" + spec.name() + "] is missing (" + spec.help() +
                                   "); add it with at least its required keys"});
        continue;
      }
    }
    CaseTable t = validate_table(spec, tv, tv ? line_of(*tv) : 0, -1);
    emit(spec, t, false);
    result.tables_[spec.name()] = std::move(t);
  }

  for (const auto& [key, value] : foreign_raw)
    result.foreign_[key] =
        scales.physical ? value_text(to_lattice_loosely(value, scales)) : toml::format(value);
  result.scales_ = scales;
  // --set on a foreign plain section overrides what foreign_value() reports (its owner applies it
  // too).
  for (const auto& o : ovs)
    if (!o.used && o.index < 0 &&
        std::find(schema.foreign_sections().begin(), schema.foreign_sections().end(), o.section) !=
            schema.foreign_sections().end())
      result.foreign_[o.section + "." + o.key] =
          scales.physical ? value_text(to_lattice_loosely(
                                [&] {
                                  try {
                                    std::istringstream is("v = " + o.raw);
                                    return toml::parse(is, "--set").as_table().at("v");
                                  } catch (const std::exception&) {
                                    return toml::value(o.raw);
                                  }
                                }(),
                                scales))
                          : o.raw;
  for (const auto& o : ovs) {
    if (o.used) continue;
    const auto* spec = schema.find(o.section);
    auto top = split(o.section, '.')[0];
    if (spec == nullptr &&
        std::find(schema.foreign_sections().begin(), schema.foreign_sections().end(), top) !=
            schema.foreign_sections().end())
      continue;  // validated by the executable that owns it
    std::string msg = "--set " + o.text + ": ";
    if (spec != nullptr && spec->find(o.key) != nullptr) {
      // The key exists: the index is what is wrong.
      if (!spec->is_repeated())
        msg += "[" + o.section + "] is a plain section; write --set " + o.section + "." + o.key +
               "=" + o.raw;
      else
        msg += "the case has " + std::to_string(result.tables(o.section).size()) + " [[" +
               o.section + "]] entries; the index counts from 0";
    } else if (spec == nullptr) {
      std::vector<std::string> names;
      for (const auto& s : schema.sections()) names.push_back(s.name());
      msg += "unknown section [" + o.section + "]";
      auto guess = closest(o.section, names);
      if (!guess.empty()) msg += " (did you mean [" + guess + "]?)";
    } else {
      std::vector<std::string> keys;
      for (const auto& k : spec->keys()) keys.push_back(k.name());
      msg += "unknown key " + o.section + "." + o.key;
      auto guess = closest(o.key, keys);
      if (!guess.empty()) msg += " (did you mean " + o.section + "." + guess + "?)";
    }
    problems.push_back({0, msg});
  }

  if (!problems.empty()) {
    std::stable_sort(problems.begin(), problems.end(),
                     [](const Problem& a, const Problem& b) { return a.line < b.line; });
    std::string all;
    for (const auto& p : problems) all += (all.empty() ? "" : "\n") + p.text;
    throw InputError(all);
  }
  result.resolved_ = resolved.str();
  return result;
}

// ---------------------------------------------------------------------------------------------

std::optional<std::string> Case::foreign_value(const std::string& dotted) const {
  auto it = foreign_.find(dotted);
  if (it == foreign_.end()) return std::nullopt;
  return it->second;
}

std::optional<std::string> Case::lattice_value(const std::string& dotted) const {
  const auto dot = dotted.rfind('.');
  if (dot != std::string::npos) {
    auto t = tables_.find(dotted.substr(0, dot));
    if (t != tables_.end()) {
      auto e = t->second.entries_.find(dotted.substr(dot + 1));
      if (e != t->second.entries_.end()) return format_value(e->second.value);
    }
  }
  return foreign_value(dotted);
}

void Case::annotate(const std::string& section, const std::vector<std::string>& lines) {
  auto it = std::find_if(section_ends_.rbegin(), section_ends_.rend(),
                         [&](const auto& s) { return s.first == section; });
  if (it == section_ends_.rend() || lines.empty()) return;
  std::string text;
  for (const auto& l : lines) text += "# " + l + "\n";
  const std::size_t at = it->second;
  resolved_.insert(at, text);
  for (auto& s : section_ends_)
    if (s.second >= at) s.second += text.size();
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  // Optimal-string-alignment distance: insertions, deletions, substitutions and adjacent
  // transpositions each cost 1 ("tua" is one edit from "tau").
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const auto& c : candidates) {
    std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  // Accept up to a third of the word's length (at least 1, at most 3 edits).
  std::size_t limit = std::clamp<std::size_t>(word.size() / 3, 1, 3);
  return best_d <= limit ? best : std::string();
}

}  // namespace lbfea::coupling
