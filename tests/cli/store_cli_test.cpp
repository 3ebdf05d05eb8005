// `tumbler info FILE.h5`: bad HDF5 files (missing, not HDF5, truncated, foreign) give one
// clear line naming the file, exit code 2 and no stdout; a file in the store's layout written
// here with the plain HDF5 C API (not tumbler's writer) is read.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::LineCount;
using tumbler::testing::RunCli;

fs::path Dir() {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / "store_cli";
  fs::create_directories(d);
  return d;
}

void StringAttr(hid_t obj, const char* name, const std::string& value) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, value.size() + 1);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, value.c_str());
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

// A minimal tumbler-layout file: /h5md (version 1.1, author, creator), /meta kind, and an
// observation table with two columns of `rows` rows. `with_meta = false` makes a foreign H5MD.
void WriteHandMade(const fs::path& p, bool with_meta, hsize_t rows) {
  const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t h5md = H5Gcreate2(f, "/h5md", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t two = 2;
  const hid_t sp2 = H5Screate_simple(1, &two, nullptr);
  const hid_t va = H5Acreate2(h5md, "version", H5T_STD_I32LE, sp2, H5P_DEFAULT, H5P_DEFAULT);
  const int version[2] = {1, 1};
  H5Awrite(va, H5T_NATIVE_INT, version);
  H5Aclose(va);
  H5Sclose(sp2);
  const hid_t author = H5Gcreate2(h5md, "author", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  StringAttr(author, "name", "test");
  H5Gclose(author);
  const hid_t creator = H5Gcreate2(h5md, "creator", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  StringAttr(creator, "name", "hand-made");
  StringAttr(creator, "version", "0");
  H5Gclose(creator);
  H5Gclose(h5md);
  if (with_meta) {
    const hid_t meta = H5Gcreate2(f, "/meta", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    StringAttr(meta, "kind", "experiment");
    StringAttr(meta, "tool_version", "hand");
    H5Gclose(meta);
  }
  const hid_t obs = H5Gcreate2(f, "/observations", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t band = H5Gcreate2(obs, "band", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<double> v(rows);
  for (hsize_t i = 0; i < rows; ++i) v[i] = 0.001 * static_cast<double>(i);
  const hid_t sp = H5Screate_simple(1, &rows, nullptr);
  for (const char* col : {"rotations", "center"}) {
    const hid_t ds = H5Dcreate2(band, col, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    StringAttr(ds, "unit", col[0] == 'r' ? "1" : "m");
    H5Dclose(ds);
  }
  H5Sclose(sp);
  // columns = ["rotations", "center"] as a fixed-length string array.
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, 10);
  const hsize_t ncol = 2;
  const hid_t csp = H5Screate_simple(1, &ncol, nullptr);
  const hid_t ca = H5Acreate2(band, "columns", t, csp, H5P_DEFAULT, H5P_DEFAULT);
  const char names[2][10] = {"rotations", "center"};
  H5Awrite(ca, t, names);
  H5Aclose(ca);
  H5Sclose(csp);
  H5Tclose(t);
  H5Gclose(band);
  H5Gclose(obs);
  H5Fclose(f);
}

void ExpectOneLineExit2(const fs::path& p, const std::string& expect) {
  const auto r = RunCli("info '" + p.string() + "' --json");
  EXPECT_EQ(r.exit_code, 2) << p;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(p.filename().string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(expect), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("\"exit_code\":2"), std::string::npos) << r.out;  // --json: the error as JSON
  EXPECT_EQ(r.err.find("HDF5-DIAG"), std::string::npos) << "HDF5's error stack leaked:\n" << r.err;
}

TEST(StoreCli, InfoReadsAFileInTheStoreLayout) {
  const fs::path p = Dir() / "handmade.h5";
  WriteHandMade(p, /*with_meta=*/true, 5);
  const auto r = RunCli("info '" + p.string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.at("kind"), "experiment");
  EXPECT_EQ(j.at("frames"), 0);
  ASSERT_EQ(j.at("tables").size(), 1u);
  EXPECT_EQ(j.at("tables")[0].at("name"), "band");
  EXPECT_EQ(j.at("tables")[0].at("rows"), 5);
  EXPECT_EQ(j.at("tables")[0].at("columns")[1].at("unit"), "m");
}

TEST(StoreCli, BadFilesGiveOneLineAndExitCode2) {
  const fs::path d = Dir();
  ExpectOneLineExit2(d / "missing.h5", "no such file");
  { std::ofstream(d / "notes.h5") << "x y\n1 2\n"; }
  ExpectOneLineExit2(d / "notes.h5", "not an HDF5 file");
  WriteHandMade(d / "whole.h5", true, 20000);
  fs::copy_file(d / "whole.h5", d / "truncated.h5", fs::copy_options::overwrite_existing);
  fs::resize_file(d / "truncated.h5", fs::file_size(d / "whole.h5") * 2 / 3);
  ExpectOneLineExit2(d / "truncated.h5", "truncated");
  WriteHandMade(d / "foreign.h5", /*with_meta=*/false, 3);
  ExpectOneLineExit2(d / "foreign.h5", "not a tumbler file");
  {
    const hid_t f = H5Fcreate((d / "plain.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(H5Gcreate2(f, "/data", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    H5Fclose(f);
  }
  ExpectOneLineExit2(d / "plain.h5", "not a tumbler file");
}

}  // namespace
