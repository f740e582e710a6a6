// The structure of an XDMF time series as ParaView's readers need it, read by a small tag scanner
// written for the tests (no XML library): a Domain holding one temporal Collection grid that holds
// one Uniform grid per step, each with one <Time> and no grid inside it, and every HDF DataItem
// naming "file.h5:/dataset". Issue 17: a Uniform grid inside a Uniform grid crashed ParaView's
// legacy reader and left the XDMF3 reader without arrays.
#pragma once

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace lbfea::test {

struct XdmfStep {
  std::string time;                     ///< the <Time Value="..."> of the step's grid
  int times = 0;                        ///< how many <Time> elements the grid holds
  int grids_inside = 0;                 ///< grids nested in the step's grid (must be 0)
  std::vector<std::string> attributes;  ///< the Name of each <Attribute>, in order
  std::vector<std::string> hdf_paths;   ///< the text of each HDF DataItem, "file.h5:/dataset"
};

struct XdmfStructure {
  bool well_formed = false;     ///< every opened tag closed, in order
  int collections = 0;          ///< temporal Collection grids (must be 1)
  int grids_outside = 0;        ///< grids not in the collection (must be 0)
  std::vector<XdmfStep> steps;  ///< the collection's direct children, in order
  std::string error;            ///< why the scan stopped, if it did
  bool ok() const {             ///< the structure both readers open
    if (!well_formed || collections != 1 || grids_outside != 0 || steps.empty()) return false;
    for (const auto& s : steps) {
      if (s.times != 1 || s.grids_inside != 0) return false;
      for (const auto& p : s.hdf_paths) {
        const auto c = p.find(':');
        if (c == std::string::npos || p.compare(c, 2, ":/") != 0) return false;
      }
    }
    return true;
  }
};

namespace detail {
inline std::string xml_attribute(const std::string& tag, const std::string& key) {
  const std::string k = " " + key + "=\"";
  const auto b = tag.find(k);
  if (b == std::string::npos) return {};
  const auto e = tag.find('"', b + k.size());
  return tag.substr(b + k.size(), e - b - k.size());
}
}  // namespace detail

inline XdmfStructure scan_xdmf(const std::string& text) {
  XdmfStructure out;
  struct Open {
    std::string name;
    int step = -1;  ///< index into out.steps for a step's grid
    std::string tag;
  };
  std::vector<Open> stack;
  int collection_depth = -1;  // stack depth of the collection grid
  std::size_t pos = 0;
  while ((pos = text.find('<', pos)) != std::string::npos) {
    const auto end = text.find('>', pos);
    if (end == std::string::npos) {
      out.error = "unterminated tag";
      return out;
    }
    std::string tag = text.substr(pos, end - pos + 1);
    const std::size_t text_from = end + 1;
    pos = end + 1;
    if (tag.starts_with("<?") || tag.starts_with("<!")) continue;
    const bool closing = tag[1] == '/', empty = tag[tag.size() - 2] == '/';
    std::size_t n = closing ? 2 : 1;
    std::string name;
    while (n < tag.size() && (std::isalnum(static_cast<unsigned char>(tag[n])) || tag[n] == '_'))
      name += tag[n++];
    if (closing) {
      if (stack.empty() || stack.back().name != name) {
        out.error = "</" + name + "> closes nothing open";
        return out;
      }
      if (int(stack.size()) - 1 == collection_depth) collection_depth = -1;
      stack.pop_back();
      continue;
    }
    int step = -1;  // the step whose grid encloses this tag
    for (const auto& o : stack)
      if (o.step >= 0) step = o.step;
    Open o{name, -1, tag};
    if (name == "Grid") {
      if (detail::xml_attribute(tag, "GridType") == "Collection" &&
          detail::xml_attribute(tag, "CollectionType") == "Temporal") {
        ++out.collections;
        if (step >= 0) ++out.steps[std::size_t(step)].grids_inside;
        collection_depth = int(stack.size());
      } else if (step >= 0) {
        ++out.steps[std::size_t(step)].grids_inside;
      } else if (collection_depth >= 0 && int(stack.size()) == collection_depth + 1) {
        out.steps.push_back({});
        o.step = int(out.steps.size()) - 1;
      } else {
        ++out.grids_outside;
      }
    } else if (step >= 0 && name == "Time") {
      ++out.steps[std::size_t(step)].times;
      out.steps[std::size_t(step)].time = detail::xml_attribute(tag, "Value");
    } else if (step >= 0 && name == "Attribute") {
      out.steps[std::size_t(step)].attributes.push_back(detail::xml_attribute(tag, "Name"));
    } else if (step >= 0 && name == "DataItem" && !empty &&
               detail::xml_attribute(tag, "Format") == "HDF") {
      const auto close = text.find('<', text_from);
      std::string body = text.substr(text_from, close - text_from);
      while (!body.empty() && std::isspace(static_cast<unsigned char>(body.back())))
        body.pop_back();
      while (!body.empty() && std::isspace(static_cast<unsigned char>(body.front())))
        body.erase(0, 1);
      out.steps[std::size_t(step)].hdf_paths.push_back(body);
    }
    if (!empty) stack.push_back(o);
  }
  out.well_formed = stack.empty();
  if (!stack.empty()) out.error = "<" + stack.back().name + "> never closed";
  return out;
}

inline XdmfStructure scan_xdmf_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  return scan_xdmf(std::string(std::istreambuf_iterator<char>(in), {}));
}

}  // namespace lbfea::test
