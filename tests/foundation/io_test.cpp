// HDF5 and XDMF output: a file appears only when complete (temporary name, then rename), reads back
// exactly, and an abandoned file leaves nothing behind; the XDMF series has the structure
// ParaView's readers open.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>
#include <unistd.h>

#include "../common/xdmf_structure.hpp"

#include "coupling_protocol/case/case_file.hpp"
#include "coupling_protocol/io/h5.hpp"

using namespace lbfea::coupling;
namespace fs = std::filesystem;

namespace {
fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() / ("lbfea_io_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(H5, WritesAtomicallyAndReadsBackBitForBit) {
  fs::path p = temp_dir() / "fields.h5";
  std::vector<double> rho{1.0, 1.0 + 1e-15, 0.5, -2.25, 3.0, 1e-300};
  std::vector<std::int32_t> ids{1, -2, 3};
  {
    io::H5File f(p);
    f.write("fluid/density", rho.data(), {2, 3});
    f.write("ids", ids.data(), {3});
    f.attribute("time", 12.5);
    f.attribute("case", std::string("[fluid]\nnx = 8\n"));
    EXPECT_FALSE(fs::exists(p)) << "the final name must not exist before commit";
    f.commit();
  }
  ASSERT_TRUE(fs::exists(p));
  EXPECT_FALSE(fs::exists(fs::path(p.string() + ".tmp")));
  io::H5Reader r(p);
  EXPECT_EQ(r.dims("fluid/density"), (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(r.read_double("fluid/density"), rho);
  EXPECT_EQ(r.read_int32("ids"), ids);
  EXPECT_DOUBLE_EQ(r.attribute_double("time"), 12.5);
  EXPECT_EQ(r.attribute_string("case"), "[fluid]\nnx = 8\n");
  EXPECT_THROW(r.attribute_string("time"), InputError);
  EXPECT_FALSE(r.has("fluid/missing"));
  EXPECT_FALSE(r.has("nogroup/missing"));
}

TEST(H5, AbandonedFileLeavesNothing) {
  fs::path p = temp_dir() / "abandoned.h5";
  {
    io::H5File f(p);
    double x = 1;
    f.write("x", &x, {1});
  }
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(fs::path(p.string() + ".tmp")));
}

TEST(H5, CorruptFileIsInputError) {
  fs::path p = temp_dir() / "corrupt.h5";
  std::ofstream(p) << "not hdf5";
  EXPECT_THROW(io::H5Reader r(p), InputError);
}

// Guards the series' structure (issue 17): one temporal collection holding one Uniform grid per
// step with its <Time>, no grid nested in a step's grid, the file complete after every add.
TEST(Xdmf, SeriesHoldsOneUniformGridPerStep) {
  fs::path x = temp_dir() / "series.xmf";
  io::XdmfSeries s(x, "fluid");
  const std::string children =
      "        <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"2 2 2\"/>\n"
      "        <Attribute Name=\"density\" AttributeType=\"Scalar\" Center=\"Node\">" +
      io::xdmf_data_item("a.h5", "density", {2, 2, 2}, "Float", 8) + "</Attribute>\n";
  s.add_step(0.0, children);
  s.add_step(10.0, children);
  std::ifstream in(x);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_EQ(text.find("</Xdmf>"), text.size() - 8);
  const auto st = lbfea::test::scan_xdmf(text);
  EXPECT_TRUE(st.ok()) << st.error << "\n" << text;
  EXPECT_EQ(st.collections, 1);
  ASSERT_EQ(st.steps.size(), 2u);
  EXPECT_EQ(st.steps[1].time, "10");
  for (const auto& step : st.steps) {
    EXPECT_EQ(step.grids_inside, 0);
    EXPECT_EQ(step.attributes, std::vector<std::string>{"density"});
    EXPECT_EQ(step.hdf_paths, std::vector<std::string>{"a.h5:/density"});
  }
}

// Guards the caller's side of that contract: a <Grid> passed as a step's children would nest
// grids, and is refused before anything is written.
TEST(Xdmf, SeriesRefusesANestedGrid) {
  fs::path x = temp_dir() / "nested.xmf";
  io::XdmfSeries s(x, "fluid");
  EXPECT_THROW(s.add_step(0.0, "<Grid GridType=\"Uniform\"></Grid>\n"), std::logic_error);
  EXPECT_FALSE(fs::exists(x));
}

// Guards the HDF path of a DataItem: always "file.h5:/dataset", the dataset absolute in the file,
// whether or not the caller wrote the leading '/'.
TEST(Xdmf, DataItemNamesAnAbsoluteDataset) {
  const std::string item =
      "<DataItem Dimensions=\"4 3\" NumberType=\"Float\" Precision=\"8\" "
      "Format=\"HDF\">a.h5:/rho</DataItem>";
  EXPECT_EQ(io::xdmf_data_item("a.h5", "/rho", {4, 3}, "Float", 8), item);
  EXPECT_EQ(io::xdmf_data_item("a.h5", "rho", {4, 3}, "Float", 8), item);
}

// Guards the scanner the output tests rely on: it sees a Uniform grid nested in a step's grid (the
// fluid's output before issue 17) and a dataset path without its '/'.
TEST(Xdmf, ScannerSeesNestingAndRelativePaths) {
  const std::string nested =
      "<Xdmf><Domain><Grid GridType=\"Collection\" CollectionType=\"Temporal\">"
      "<Grid GridType=\"Uniform\"><Time Value=\"0\"/><Grid Name=\"fluid\" GridType=\"Uniform\">"
      "<Time Value=\"0\"/></Grid></Grid></Grid></Domain></Xdmf>";
  const auto a = lbfea::test::scan_xdmf(nested);
  EXPECT_TRUE(a.well_formed);
  ASSERT_EQ(a.steps.size(), 1u);
  EXPECT_EQ(a.steps[0].grids_inside, 1);
  EXPECT_FALSE(a.ok());
  const std::string relative =
      "<Xdmf><Domain><Grid GridType=\"Collection\" CollectionType=\"Temporal\">"
      "<Grid GridType=\"Uniform\"><Time Value=\"0\"/><Attribute Name=\"rho\">"
      "<DataItem Format=\"HDF\">a.h5:rho</DataItem></Attribute></Grid></Grid></Domain></Xdmf>";
  const auto b = lbfea::test::scan_xdmf(relative);
  EXPECT_TRUE(b.well_formed);
  EXPECT_EQ(b.steps.at(0).hdf_paths, std::vector<std::string>{"a.h5:rho"});
  EXPECT_FALSE(b.ok());
}
