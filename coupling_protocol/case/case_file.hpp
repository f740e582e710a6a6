// Case files: one TOML file per scene, validated as a whole against a schema before anything runs.
//
// A case has sections per component ([fluid], [solid], [coupling], [output], [run], [units]).
// Each executable validates the sections it owns plus the common ones ([run], [output], [units]);
// sections owned by another component are left to that component's validator, and any other
// section name is an error with a "did you mean". Every error is an InputError whose message names
// the file, line and key, the value, and what is allowed (exit status 2).
//
// Values are lattice units unless a key's name says otherwise (e.g. `shear_rate_si`). A key that
// declares a physical dimension (KeySpec::dimension) may instead be written as a string with a
// unit, e.g. `shear_rate = "1000 1/s"`, when [units] sets physical scales (units.dx or
// units.reference_length, with units.viscosity or units.dt; docs/units.md): the loader converts it
// to lattice units, so every solver reads lattice numbers, and the resolved case shows the
// physical input next to the lattice value. A unit without physical scales, an unknown unit or one
// of the wrong dimension is an InputError naming the key.
// `--set section.key=value` overrides are parsed as TOML values and validated the same way; their
// errors cite the override instead of a file line.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "coupling_protocol/errors/errors.hpp"
#include "coupling_protocol/units/physical_units.hpp"

namespace lbfea::coupling {

enum class ValueType { Integer, Real, Boolean, String, RealArray, IntegerArray, StringArray };

/// A default or validated value; arrays hold their elements in order.
struct Value {
  ValueType type = ValueType::Integer;
  std::int64_t integer = 0;
  double real = 0.0;
  bool boolean = false;
  std::string string;
  std::vector<double> reals;
  std::vector<std::int64_t> integers;
  std::vector<std::string> strings;
};

/// One key of a section: its type, default (none = required), range and allowed choices.
class KeySpec {
 public:
  KeySpec(std::string name, ValueType type) : name_(std::move(name)), type_(type) {}

  // Fluent set-up, e.g. `s.real("tau").def(0.8).greater_than(0.5, "viscosity would be negative")`.
  KeySpec& def(double v);
  KeySpec& def(std::int64_t v);
  KeySpec& def(int v) { return def(static_cast<std::int64_t>(v)); }
  KeySpec& def(bool v);
  KeySpec& def(const char* v) { return def(std::string(v)); }
  KeySpec& def(std::string v);
  KeySpec& def(std::vector<double> v);
  KeySpec& def(std::vector<std::int64_t> v);
  KeySpec& def(std::vector<std::string> v);
  KeySpec& required() {
    default_.reset();
    return *this;
  }
  KeySpec& greater_than(double lo, std::string why = {});
  KeySpec& at_least(double lo, std::string why = {});
  KeySpec& less_than(double hi, std::string why = {});
  KeySpec& at_most(double hi, std::string why = {});
  KeySpec& choices(std::vector<std::string> allowed);
  KeySpec& length(std::size_t n);  ///< arrays: exact element count
  KeySpec& help(std::string text);
  /// Real and real-array keys: the physical dimension, so the value may be given with a unit.
  KeySpec& dimension(units::Dimension d);

  const std::string& name() const { return name_; }
  const std::optional<units::Dimension>& dimension() const { return dimension_; }
  ValueType type() const { return type_; }
  const std::optional<Value>& default_value() const { return default_; }
  const std::string& help_text() const { return help_; }

  /// Empty string when `v` is allowed, else a sentence saying what is allowed.
  std::string check(const Value& v) const;
  std::string allowed() const;  ///< e.g. "a real number > 0.5"

 private:
  std::string name_;
  ValueType type_;
  std::optional<Value> default_;
  std::optional<double> lo_, hi_;
  bool lo_strict_ = false, hi_strict_ = false;
  std::string lo_why_, hi_why_;
  std::vector<std::string> choices_;
  std::optional<std::size_t> length_;
  std::string help_;
  std::optional<units::Dimension> dimension_;
};

/// The keys of one section, e.g. "fluid" or "fluid.walls" (a nested TOML table).
class SectionSchema {
 public:
  SectionSchema(std::string name, std::string help)
      : name_(std::move(name)), help_(std::move(help)) {}
  KeySpec& integer(const std::string& key);
  KeySpec& real(const std::string& key);
  KeySpec& boolean(const std::string& key);
  KeySpec& string(const std::string& key);
  KeySpec& reals(const std::string& key);
  KeySpec& integers(const std::string& key);
  KeySpec& strings(const std::string& key);

  SectionSchema& optional() {
    required_ = false;
    return *this;
  }  ///< may be absent from the file
  SectionSchema& repeated() {
    repeated_ = true;
    required_ = false;
    return *this;
  }  ///< [[array.of.tables]]

  const std::string& name() const { return name_; }
  const std::string& help() const { return help_; }
  bool is_required() const { return required_; }
  bool is_repeated() const { return repeated_; }
  const std::vector<KeySpec>& keys() const { return keys_; }
  const KeySpec* find(const std::string& key) const;

 private:
  KeySpec& add(const std::string& key, ValueType t);
  std::string name_, help_;
  bool required_ = true;
  bool repeated_ = false;
  std::vector<KeySpec> keys_;
};

/// What one executable validates: its own sections plus the common ones.
class Schema {
 public:
  /// A schema that already holds the common sections [run], [output] and [units].
  static Schema with_common_sections();
  SectionSchema& section(const std::string& name, const std::string& help);
  /// A top-level section that another executable validates (skipped here, but a known name).
  Schema& foreign(const std::string& top_level_name);

  const std::vector<SectionSchema>& sections() const { return sections_; }
  const SectionSchema* find(const std::string& name) const;
  const std::vector<std::string>& foreign_sections() const { return foreign_; }

 private:
  std::vector<SectionSchema> sections_;
  std::vector<std::string> foreign_;
};

/// A validated section (or one entry of a repeated section): typed getters, every default filled.
class CaseTable {
 public:
  const std::string& section() const { return section_; }
  std::int64_t integer(const std::string& key) const;
  double real(const std::string& key) const;
  bool boolean(const std::string& key) const;
  const std::string& string(const std::string& key) const;
  const std::vector<double>& reals(const std::string& key) const;
  const std::vector<std::int64_t>& integers(const std::string& key) const;
  const std::vector<std::string>& strings(const std::string& key) const;
  /// True when the key was written in the file or given with --set (not a default), or derived
  /// from physical [units] (units.dx_m, dt_s, rho_kg_m3; fluid.tau from units.dt).
  bool given(const std::string& key) const;
  /// The physical input a key was converted from ("1000 1/s"), or empty.
  const std::string& physical(const std::string& key) const;
  /// "cases/x.toml:14" or "--set fluid.tau=0.49" or "cases/x.toml (default)".
  std::string where(const std::string& key) const;
  /// An InputError for a cross-key check, formatted like the schema's own errors:
  /// "<where>: <section>.<key> = <value> <message>".
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

 private:
  friend class Case;
  struct Entry {
    Value value;
    std::string where;
    bool given = false;
    std::string physical;  ///< the input with its unit, when converted to lattice units
  };
  const Entry& entry(const std::string& key, ValueType t) const;
  std::string section_;
  std::map<std::string, Entry> entries_;
  std::vector<std::string> order_;
};

/// A whole validated case.
class Case {
 public:
  /// Parses and validates `path` against `schema`, applying `overrides` ("section.key=value").
  /// Throws InputError listing every problem found (not just the first).
  static Case load(const std::filesystem::path& path, const Schema& schema,
                   const std::vector<std::string>& overrides = {});

  const std::filesystem::path& path() const { return path_; }
  std::string name() const {
    return path_.stem().string();
  }                                            ///< "poiseuille" for cases/poiseuille.toml
  bool has(const std::string& section) const;  ///< present in the file (or required)
  const CaseTable& table(const std::string& section) const;  ///< throws if absent and optional
  const std::vector<CaseTable>& tables(const std::string& repeated_section) const;
  /// True when the file has this top-level section (owned here or foreign).
  bool file_has_top_level(const std::string& name) const;
  /// TOML text of every owned section with defaults filled in and help as comments.
  const std::string& resolved_toml() const { return resolved_; }
  /// FNV-1a 64 hash of resolved_toml(): identifies the scene in the coupling handshake.
  std::uint64_t hash() const;
  /// A key of a foreign plain section ("fluid.tau") as TOML text, --set overrides applied; not
  /// validated here (its owner validates it). For a solver that needs one of its peer's scales.
  std::optional<std::string> foreign_value(const std::string& dotted) const;
  /// A key of a plain section, owned (validated, defaults filled) or foreign (as foreign_value),
  /// as TOML text in lattice units (unit strings converted); nullopt when absent.
  std::optional<std::string> lattice_value(const std::string& dotted) const;
  /// The scales [units] sets (defaults 1, `physical` false without physical inputs).
  const units::Scales& scales() const { return scales_; }
  /// Adds comment lines (each prefixed "# ") at the end of `section`'s block in resolved_toml(),
  /// e.g. the dimensionless groups a solver derives; ignored when the section is not written.
  void annotate(const std::string& section, const std::vector<std::string>& lines);

 private:
  std::filesystem::path path_;
  std::map<std::string, CaseTable> tables_;
  std::map<std::string, std::vector<CaseTable>> repeated_;
  std::vector<std::string> top_level_;
  std::string resolved_;
  std::map<std::string, std::string> foreign_;
  units::Scales scales_;
  std::vector<std::pair<std::string, std::size_t>> section_ends_;  ///< in resolved_, in order
};

/// Levenshtein distance, for "did you mean".
std::size_t edit_distance(const std::string& a, const std::string& b);
/// The closest candidate within a small distance, or empty.
std::string closest(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace lbfea::coupling
