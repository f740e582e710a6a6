#include "solid_fea/mesh/gmsh.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "coupling_protocol/errors/errors.hpp"

namespace lbfea::solid {

namespace {

using coupling::InputError;

class Lines {
 public:
  Lines(const std::string& text, std::string file) : file_(std::move(file)) {
    std::istringstream in(text);
    std::string l;
    while (std::getline(in, l)) {
      if (!l.empty() && l.back() == '\r') l.pop_back();
      lines_.push_back(l);
    }
  }
  bool done() const { return pos_ >= lines_.size(); }
  int line_no() const { return static_cast<int>(pos_); }  // 1-based number of the line last read
  const std::string& next() {
    if (done()) fail_at(static_cast<int>(lines_.size()), "unexpected end of file");
    return lines_[pos_++];
  }
  std::istringstream next_stream() { return std::istringstream(next()); }
  [[noreturn]] void fail(const std::string& what) const { fail_at(line_no(), what); }
  [[noreturn]] void fail_at(int line, const std::string& what) const {
    throw InputError(file_ + ":" + std::to_string(line) + ": " + what +
                     " (expected Gmsh MSH 4.1 ASCII; export with `gmsh -save -format msh41`)");
  }

 private:
  std::string file_;
  std::vector<std::string> lines_;
  std::size_t pos_ = 0;
};

template <class... T>
void read_all(Lines& in, std::istringstream& s, const char* what, T&... v) {
  if (!((s >> v) && ...)) in.fail(std::string("cannot read ") + what);
}

void expect_end(Lines& in, const std::string& section) {
  if (in.next() != "$End" + section) in.fail("expected $End" + section);
}

}  // namespace

namespace {

/// One pass over an MSH 4.1 ASCII text, a method per section; what a section needs from an
/// earlier one (the entities' groups, the node tags) is kept here.
class GmshReader {
 public:
  GmshReader(const std::string& text, const std::string& file_name) : in(text, file_name) {}
  GmshMesh read() {
    while (!in.done()) {
      const std::string head = in.next();
      if (head.empty()) continue;
      if (head == "$MeshFormat")
        format();
      else if (head == "$PhysicalNames")
        physical_names();
      else if (head == "$Entities")
        entities();
      else if (head == "$Nodes")
        read_nodes();
      else if (head == "$Elements")
        elements();
      else if (head[0] == '$')
        skip(head);
      else
        in.fail("unexpected text '" + head.substr(0, 40) + "' outside a section");
    }
    finish();
    return std::move(m);
  }

 private:
  void format() {
    auto s = in.next_stream();
    double version = 0;
    int type = -1, size = 0;
    read_all(in, s, "version, file-type and data-size", version, type, size);
    if (version < 4.1 - 1e-9 || version >= 5)
      in.fail("MSH version " + std::to_string(version) + " is not 4.1");
    if (type != 0) in.fail("binary MSH files are not supported");
    expect_end(in, "MeshFormat");
    have_format = true;
  }

  void physical_names() {
    auto s = in.next_stream();
    int n = 0;
    read_all(in, s, "the number of physical names", n);
    for (int i = 0; i < n; ++i) {
      auto t = in.next_stream();
      int dim = 0, tag = 0;
      std::string name;
      read_all(in, t, "a physical name (dim tag \"name\")", dim, tag);
      std::getline(t, name);
      auto a = name.find('"'), b = name.rfind('"');
      name = (a != std::string::npos && b > a) ? name.substr(a + 1, b - a - 1) : name;
      m.group_names[tag] = name;
      names[{dim, tag}] = name;
    }
    expect_end(in, "PhysicalNames");
  }

  void entities() {
    auto s = in.next_stream();
    int counts[4] = {0, 0, 0, 0};
    read_all(in, s, "the entity counts", counts[0], counts[1], counts[2], counts[3]);
    for (int dim = 0; dim < 4; ++dim)
      for (int e = 0; e < counts[dim]; ++e) {
        auto t = in.next_stream();
        int tag = 0;
        double box[6];
        read_all(in, t, "an entity tag", tag);
        int nbox = dim == 0 ? 3 : 6;
        for (int k = 0; k < nbox; ++k) read_all(in, t, "an entity bounding box", box[k]);
        int nphys = 0;
        read_all(in, t, "the number of physical tags", nphys);
        for (int k = 0; k < nphys; ++k) {
          int p = 0;
          read_all(in, t, "a physical tag", p);
          entity_groups[{dim, tag}].push_back(p);
        }
      }
    expect_end(in, "Entities");
  }

  void read_nodes() {
    auto s = in.next_stream();
    std::size_t blocks = 0, total = 0, lo = 0, hi = 0;
    read_all(in, s, "numEntityBlocks numNodes minNodeTag maxNodeTag", blocks, total, lo, hi);
    m.nodes.reserve(total);
    for (std::size_t b = 0; b < blocks; ++b) {
      auto h = in.next_stream();
      int dim = 0, tag = 0, parametric = 0;
      std::size_t count = 0;
      read_all(in, h, "a node block header (dim tag parametric count)", dim, tag, parametric,
               count);
      std::vector<std::size_t> tags(count);
      for (auto& t : tags) {
        auto l = in.next_stream();
        read_all(in, l, "a node tag", t);
      }
      for (std::size_t t : tags) {
        auto l = in.next_stream();
        Vec3 x;
        read_all(in, l, "node coordinates x y z", x.x(), x.y(), x.z());
        if (!node_index.emplace(t, static_cast<int>(m.nodes.size())).second)
          in.fail("node tag " + std::to_string(t) + " appears twice");
        m.nodes.push_back(x);
      }
    }
    if (m.nodes.size() != total)
      in.fail("the $Nodes header announces " + std::to_string(total) + " nodes, blocks hold " +
              std::to_string(m.nodes.size()));
    expect_end(in, "Nodes");
    have_nodes = true;
  }

  void elements() {
    if (!have_nodes) in.fail("$Elements before $Nodes");
    auto s = in.next_stream();
    std::size_t blocks = 0, total = 0, lo = 0, hi = 0;
    read_all(in, s, "numEntityBlocks numElements minElementTag maxElementTag", blocks, total, lo,
             hi);
    for (std::size_t b = 0; b < blocks; ++b) element_block();
    expect_end(in, "Elements");
  }

  void element_block() {
    auto h = in.next_stream();
    int dim = 0, tag = 0, type = 0;
    std::size_t count = 0;
    read_all(in, h, "an element block header (dim tag type count)", dim, tag, type, count);
    int nn = 0;
    switch (type) {
      case 15:
        nn = 1;
        break;
      case 1:
        nn = 2;
        break;
      case 2:
        nn = 3;
        break;
      case 4:
        nn = 4;
        break;
      default:
        in.fail("element type " + std::to_string(type) +
                " is not supported (only points, type 15, 2-node lines, type 1, 3-node triangles, "
                "type 2, and 4-node tetrahedra, type 4)");
    }
    const int elem_dim = type == 15 ? 0 : type == 1 ? 1 : type == 2 ? 2 : 3;
    if (dim != elem_dim)
      in.fail("an element block of dimension " + std::to_string(dim) + " holds type " +
              std::to_string(type) + " elements (dimension " + std::to_string(elem_dim) + ")");
    static const std::vector<int> kNoGroups;
    auto git = entity_groups.find({dim, tag});
    const std::vector<int>& phys = git == entity_groups.end() ? kNoGroups : git->second;
    const int group = phys.empty() ? 0 : phys.front();
    for (std::size_t e = 0; e < count; ++e) {
      auto l = in.next_stream();
      std::size_t etag = 0;
      read_all(in, l, "an element tag", etag);
      std::array<int, 4> ids{};
      for (int k = 0; k < nn; ++k) {
        std::size_t nt = 0;
        read_all(in, l, "an element's node tags", nt);
        auto it = node_index.find(nt);
        if (it == node_index.end())
          in.fail("element " + std::to_string(etag) + " uses unknown node " + std::to_string(nt));
        ids[k] = it->second;
      }
      int index = 0;
      if (type == 15) {
        index = static_cast<int>(m.points.size());
        m.points.push_back(ids[0]);
      } else if (type == 1) {
        index = static_cast<int>(m.lines.size());
        m.lines.push_back({ids[0], ids[1]});
      } else if (type == 2) {
        index = static_cast<int>(m.triangles.size());
        m.triangles.push_back({ids[0], ids[1], ids[2]});
        m.triangle_groups.push_back(group);
      } else if (type == 4) {
        if (tet_volume(m.nodes[ids[0]], m.nodes[ids[1]], m.nodes[ids[2]], m.nodes[ids[3]]) < 0)
          std::swap(ids[2], ids[3]);
        index = static_cast<int>(m.tets.size());
        m.tets.push_back(ids);
        m.tet_groups.push_back(group);
      }
      for (int p : phys) {
        GmshGroup& g = groups[{dim, p}];
        g.elements.push_back(index);
        g.nodes.insert(g.nodes.end(), ids.begin(), ids.begin() + nn);
      }
    }
  }

  /// Sections we do not use ($Periodic, $NodeData, ...): skip to their end marker.
  void skip(const std::string& head) {
    const std::string end = "$End" + head.substr(1);
    while (in.next() != end) {
    }
  }

  void finish() {
    if (!have_format) in.fail_at(1, "no $MeshFormat section");
    if (!have_nodes) in.fail_at(1, "no $Nodes section");
    if (m.triangles.empty() && m.tets.empty()) in.fail_at(1, "no triangles or tetrahedra");
    for (auto& [key, g] : groups) {
      g.dim = key.first;
      g.tag = key.second;
      auto n = names.find(key);
      g.name = n != names.end() ? n->second : std::to_string(g.tag);
      std::sort(g.nodes.begin(), g.nodes.end());
      g.nodes.erase(std::unique(g.nodes.begin(), g.nodes.end()), g.nodes.end());
      m.groups.push_back(std::move(g));
    }
  }

  Lines in;
  GmshMesh m;
  std::map<std::pair<int, int>, std::vector<int>> entity_groups;  // (dim, entity) -> physical tags
  std::map<std::pair<int, int>, std::string> names;               // (dim, physical tag) -> name
  std::map<std::pair<int, int>, GmshGroup> groups;                // (dim, physical tag) -> group
  std::unordered_map<std::size_t, int> node_index;                // file tag -> index
  bool have_format = false, have_nodes = false;
};

}  // namespace

GmshMesh parse_gmsh(const std::string& text, const std::string& file_name) {
  return GmshReader(text, file_name).read();
}

const char* GmshGroup::kind() const {
  static const char* kinds[] = {"point", "line", "surface", "volume"};
  return dim >= 0 && dim < 4 ? kinds[dim] : "unknown";
}

std::vector<const GmshGroup*> GmshMesh::find_groups(const std::string& name) const {
  std::vector<const GmshGroup*> found;
  for (const auto& g : groups)
    if (g.name == name) found.push_back(&g);
  return found;
}

std::string GmshMesh::describe_groups() const {
  if (groups.empty()) return "the mesh has no physical groups (add Physical ... in Gmsh)";
  std::string s;
  for (const auto& g : groups)
    s += (s.empty() ? "" : ", ") + g.name + " (" + g.kind() + ", " +
         std::to_string(g.nodes.size()) + (g.nodes.size() == 1 ? " node)" : " nodes)");
  return s;
}

GmshMesh read_gmsh(const std::filesystem::path& file) {
  std::ifstream f(file);
  if (!f)
    throw InputError(file.string() +
                     ": cannot open the Gmsh mesh; check the path (relative to the case file)");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_gmsh(ss.str(), file.string());
}

}  // namespace lbfea::solid
