// The HDF5/H5MD store: round trips through StoreWriter/StoreReader, the layout checked with the
// plain HDF5 C API (independent of the store's own reading code), atomic writing, resume, and
// rejection of non-HDF5, truncated and foreign files.
#include "tumbler/core/store.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include "tumbler/core/error.h"
#include "tumbler/core/version.h"

namespace tumbler {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / ("store_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Deterministic synthetic particles: N particles, frame k.
struct Synthetic {
  std::size_t n;
  std::vector<double> pos, vel, omega, diam;
  std::vector<std::int32_t> species;
  Synthetic(std::size_t n_, int k) : n(n_) {
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) {
        pos.push_back(0.001 * static_cast<double>(i) + 0.1 * c + 0.01 * k);
        vel.push_back(-0.5 * c + 0.001 * static_cast<double>(i * (k + 1)));
        omega.push_back(3.0 * c - static_cast<double>(k));
      }
      diam.push_back(0.002 + 1e-6 * static_cast<double>(i));
      species.push_back(static_cast<std::int32_t>(i % 3));
    }
  }
  FrameView View(std::int64_t step, double time) const {
    FrameView v;
    v.step = step;
    v.time = time;
    v.position = pos;
    v.velocity = vel;
    v.angular_velocity = omega;
    v.species = species;
    v.diameter = diam;
    return v;
  }
};

FileMeta SimMeta() {
  FileMeta m;
  m.kind = FileKind::kSimulation;
  m.source = "gravity = [0.0, -9.81, 0.0]\n[material]\ndensity = 1308.0\n";
  m.source_name = "scene.toml";
  m.effects = {"friction", "rough_wall"};
  m.extra["contact_pair"] = "derived from collision_time";
  return m;
}

void WriteSample(const fs::path& target, std::size_t n, int frames, bool resumable = false) {
  StoreWriterOptions o;
  o.resumable = resumable;
  StoreWriter w(target, o);
  w.WriteMeta(SimMeta());
  for (int k = 0; k < frames; ++k) {
    Synthetic s(n, k);
    w.AppendFrame(s.View(100 * k, 1e-4 * 100 * k));
  }
  ObservationTable t;
  t.name = tables::kPasses;
  t.AddReal("z", "m", {0.01, -0.02, 0.03});
  t.AddReal("dz", "m", {0.001, 0.0, -0.002});
  t.AddInteger("id", "1", {7, 8, 9});
  t.attributes["observer"] = "wall";
  w.WriteTable(t);
  w.Commit();
}

// ---- plain HDF5 C API helpers (test-only, independent of the store's code) ----------------
std::vector<hsize_t> RawDims(hid_t file, const char* path) {
  const hid_t ds = H5Dopen2(file, path, H5P_DEFAULT);
  EXPECT_GE(ds, 0) << path;
  const hid_t sp = H5Dget_space(ds);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(sp)));
  H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  H5Sclose(sp);
  H5Dclose(ds);
  return dims;
}

template <class T>
std::vector<T> RawRead(hid_t file, const char* path, hid_t mem_type) {
  const hid_t ds = H5Dopen2(file, path, H5P_DEFAULT);
  EXPECT_GE(ds, 0) << path;
  const hid_t sp = H5Dget_space(ds);
  std::vector<T> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)));
  EXPECT_GE(H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0) << path;
  H5Sclose(sp);
  H5Dclose(ds);
  return v;
}

// A scalar string attribute of either kind: variable-length (the store's /meta text) or
// fixed-length (H5MD's author/creator strings and units).
std::string RawStringAttr(hid_t obj, const char* name) {
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  const hid_t ft = H5Aget_type(a);
  std::string out;
  if (H5Tis_variable_str(ft) > 0) {
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    char* s = nullptr;
    EXPECT_GE(H5Aread(a, t, &s), 0);
    out = s != nullptr ? s : "";
    H5free_memory(s);
    H5Tclose(t);
  } else {
    std::vector<char> buf(H5Tget_size(ft) + 1, '\0');
    EXPECT_GE(H5Aread(a, ft, buf.data()), 0);
    out = buf.data();
  }
  H5Tclose(ft);
  H5Aclose(a);
  return out;
}

// The attribute's type: class, and for strings whether fixed-length and ASCII.
struct RawAttrType {
  H5T_class_t cls = H5T_NO_CLASS;
  bool fixed = false, ascii = false, scalar = false;
};
RawAttrType RawType(hid_t obj, const char* name) {
  RawAttrType r;
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  const hid_t t = H5Aget_type(a);
  const hid_t sp = H5Aget_space(a);
  r.cls = H5Tget_class(t);
  r.scalar = H5Sget_simple_extent_type(sp) == H5S_SCALAR;
  if (r.cls == H5T_STRING) {
    r.fixed = H5Tis_variable_str(t) <= 0;
    r.ascii = H5Tget_cset(t) == H5T_CSET_ASCII;
  }
  H5Sclose(sp);
  H5Tclose(t);
  H5Aclose(a);
  return r;
}

// The pieces of the snapshot layout, read with the plain HDF5 C API from the open file f of
// WriteSample(target, n, 4).

// /h5md version {1, 1}, author and creator groups, the units module.
void ExpectH5mdHeader(hid_t f) {
  const hid_t h5md = H5Gopen2(f, "/h5md", H5P_DEFAULT);
  ASSERT_GE(h5md, 0);
  const hid_t va = H5Aopen(h5md, "version", H5P_DEFAULT);
  int version[2] = {0, 0};
  ASSERT_GE(H5Aread(va, H5T_NATIVE_INT, version), 0);
  EXPECT_EQ(version[0], 1);
  EXPECT_EQ(version[1], 1);
  H5Aclose(va);
  H5Gclose(h5md);
  // author, creator: fixed-length scalar strings (H5MD 1.1 "H5MD metadata").
  const hid_t creator = H5Gopen2(f, "/h5md/creator", H5P_DEFAULT);
  ASSERT_GE(creator, 0);
  EXPECT_EQ(RawStringAttr(creator, "name"), "tumbler");
  EXPECT_EQ(RawStringAttr(creator, "version"), kVersion);
  for (const char* a : {"name", "version"}) {
    const RawAttrType t = RawType(creator, a);
    EXPECT_TRUE(t.cls == H5T_STRING && t.fixed && t.scalar) << a;
  }
  H5Gclose(creator);
  const hid_t author = H5Gopen2(f, "/h5md/author", H5P_DEFAULT);
  ASSERT_GE(author, 0);
  EXPECT_EQ(RawStringAttr(author, "name"), DefaultAuthor());
  EXPECT_TRUE(RawType(author, "name").fixed);
  H5Gclose(author);
  // The units module: version {1, 0}, system "SI".
  const hid_t units = H5Gopen2(f, "/h5md/modules/units", H5P_DEFAULT);
  ASSERT_GE(units, 0);
  const hid_t uv = H5Aopen(units, "version", H5P_DEFAULT);
  int uver[2] = {-1, -1};
  ASSERT_GE(H5Aread(uv, H5T_NATIVE_INT, uver), 0);
  EXPECT_EQ(uver[0], 1);
  EXPECT_EQ(uver[1], 0);
  H5Aclose(uv);
  EXPECT_EQ(RawStringAttr(units, "system"), "SI");
  H5Gclose(units);
}

// /particles/all/box: dimension 3, boundary none x3 (fixed-length strings).
void ExpectBox(hid_t f) {
  const hid_t box = H5Gopen2(f, "/particles/all/box", H5P_DEFAULT);
  ASSERT_GE(box, 0);
  const hid_t da = H5Aopen(box, "dimension", H5P_DEFAULT);
  int dim = 0;
  ASSERT_GE(H5Aread(da, H5T_NATIVE_INT, &dim), 0);
  EXPECT_EQ(dim, 3);
  H5Aclose(da);
  const hid_t ba = H5Aopen(box, "boundary", H5P_DEFAULT);
  const hid_t bt = H5Aget_type(ba);
  ASSERT_EQ(H5Tget_class(bt), H5T_STRING);
  EXPECT_LE(H5Tis_variable_str(bt), 0);
  const std::size_t width = H5Tget_size(bt);
  std::vector<char> buf(3 * width);
  ASSERT_GE(H5Aread(ba, bt, buf.data()), 0);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(std::string(buf.data() + i * width, strnlen(buf.data() + i * width, width)), "none");
  H5Tclose(bt);
  H5Aclose(ba);
  H5Gclose(box);
}

// Shapes of every element; chunked + deflate + unlimited first dim. Species, diameter and id are
// time-independent elements: one dataset of N values.
void ExpectElementShapes(hid_t f, std::size_t n) {
  EXPECT_EQ(RawDims(f, "/particles/all/position/value"), (std::vector<hsize_t>{4, n, 3}));
  EXPECT_EQ(RawDims(f, "/particles/all/velocity/value"), (std::vector<hsize_t>{4, n, 3}));
  EXPECT_EQ(RawDims(f, "/particles/all/angular_velocity/value"), (std::vector<hsize_t>{4, n, 3}));
  EXPECT_EQ(RawDims(f, "/particles/all/species"), (std::vector<hsize_t>{n}));
  EXPECT_EQ(RawDims(f, "/particles/all/diameter"), (std::vector<hsize_t>{n}));
  EXPECT_EQ(RawDims(f, "/particles/all/id"), (std::vector<hsize_t>{n}));
  const std::vector<long long> ids = RawRead<long long>(f, "/particles/all/id", H5T_NATIVE_LLONG);
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(ids[i], static_cast<long long>(i));
  {
    const hid_t ds = H5Dopen2(f, "/particles/all/diameter", H5P_DEFAULT);
    EXPECT_EQ(RawStringAttr(ds, "unit"), "m");
    const RawAttrType t = RawType(ds, "unit");
    EXPECT_TRUE(t.fixed && t.ascii && t.scalar);
    H5Dclose(ds);
    const hid_t v = H5Dopen2(f, "/particles/all/velocity/value", H5P_DEFAULT);
    EXPECT_EQ(RawStringAttr(v, "unit"), "m s-1");
    H5Dclose(v);
    const hid_t w = H5Dopen2(f, "/particles/all/angular_velocity/value", H5P_DEFAULT);
    EXPECT_EQ(RawStringAttr(w, "unit"), "rad s-1");
    H5Dclose(w);
  }
  for (const char* el : {"position", "velocity", "angular_velocity"}) {
    const std::string base = std::string("/particles/all/") + el;
    EXPECT_EQ(RawDims(f, (base + "/step").c_str()), (std::vector<hsize_t>{4}));
    EXPECT_EQ(RawDims(f, (base + "/time").c_str()), (std::vector<hsize_t>{4}));
    const hid_t ds = H5Dopen2(f, (base + "/value").c_str(), H5P_DEFAULT);
    const hid_t dcpl = H5Dget_create_plist(ds);
    EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED) << el;
    bool deflate = false;
    for (int i = 0; i < H5Pget_nfilters(dcpl); ++i) {
      unsigned flags = 0;
      size_t nelem = 0;
      char name[64];
      unsigned config = 0;
      if (H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &nelem, nullptr, sizeof name, name, &config) ==
          H5Z_FILTER_DEFLATE) {
        deflate = true;
      }
    }
    EXPECT_TRUE(deflate) << el;
    const hid_t sp = H5Dget_space(ds);
    hsize_t maxdims[3] = {0, 0, 0};
    H5Sget_simple_extent_dims(sp, nullptr, maxdims);
    EXPECT_EQ(maxdims[0], H5S_UNLIMITED) << el;
    H5Sclose(sp);
    H5Pclose(dcpl);
    H5Dclose(ds);
  }
}

// Values: frame 2 position and species, steps and times.
void ExpectElementValues(hid_t f, std::size_t n) {
  const std::vector<double> pos = RawRead<double>(f, "/particles/all/position/value", H5T_NATIVE_DOUBLE);
  const Synthetic s2(n, 2);
  for (std::size_t i = 0; i < 3 * n; ++i) ASSERT_EQ(pos[2 * 3 * n + i], s2.pos[i]);
  const std::vector<int> species = RawRead<int>(f, "/particles/all/species", H5T_NATIVE_INT);
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(species[i], static_cast<int>(i % 3));
  EXPECT_EQ(RawRead<long long>(f, "/particles/all/position/step", H5T_NATIVE_LLONG),
            (std::vector<long long>{0, 100, 200, 300}));
  const std::vector<double> t = RawRead<double>(f, "/particles/all/velocity/time", H5T_NATIVE_DOUBLE);
  EXPECT_DOUBLE_EQ(t[3], 0.03);
}

// /meta attributes and an observation table (columns of one length, unit attributes).
void ExpectMetaAndTable(hid_t f) {
  const hid_t meta = H5Gopen2(f, "/meta", H5P_DEFAULT);
  ASSERT_GE(meta, 0);
  EXPECT_EQ(RawStringAttr(meta, "kind"), "simulation");
  EXPECT_EQ(RawStringAttr(meta, "source"), SimMeta().source);
  EXPECT_EQ(RawStringAttr(meta, "tool_version"), kVersion);
  H5Gclose(meta);
  // Observation table: columns same length, unit attributes.
  EXPECT_EQ(RawRead<double>(f, "/observations/passes/dz", H5T_NATIVE_DOUBLE),
            (std::vector<double>{0.001, 0.0, -0.002}));
  EXPECT_EQ(RawRead<long long>(f, "/observations/passes/id", H5T_NATIVE_LLONG), (std::vector<long long>{7, 8, 9}));
  const hid_t zc = H5Dopen2(f, "/observations/passes/z", H5P_DEFAULT);
  EXPECT_EQ(RawStringAttr(zc, "unit"), "m");
  H5Dclose(zc);
}

TEST(Store, SnapshotLayoutReadsBackWithPlainHdf5CApi) {
  const fs::path dir = TempDir("raw");
  const fs::path target = dir / "run.h5";
  const std::size_t n = 50;
  WriteSample(target, n, 4);
  ASSERT_TRUE(fs::exists(target));
  ASSERT_TRUE(fs::exists(dir / "run.xdmf"));

  const hid_t f = H5Fopen(target.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ExpectH5mdHeader(f);
  ExpectBox(f);
  ExpectElementShapes(f, n);
  ExpectElementValues(f, n);
  ExpectMetaAndTable(f);
  H5Fclose(f);
}

TEST(Store, RoundTripThroughReader) {
  const fs::path dir = TempDir("roundtrip");
  const fs::path target = dir / "run.h5";
  WriteSample(target, 20, 3);
  StoreReader r(target);
  EXPECT_EQ(r.meta().kind, FileKind::kSimulation);
  EXPECT_EQ(r.meta().source, SimMeta().source);
  EXPECT_EQ(r.meta().source_name, "scene.toml");
  EXPECT_EQ(r.meta().effects, SimMeta().effects);
  EXPECT_EQ(r.meta().extra, SimMeta().extra);
  EXPECT_EQ(r.meta().tool_version, kVersion);
  ASSERT_TRUE(r.has_snapshots());
  EXPECT_EQ(r.frame_count(), 3u);
  EXPECT_EQ(r.particle_count(), 20u);
  EXPECT_EQ(r.steps(), (std::vector<std::int64_t>{0, 100, 200}));
  const Frame fr = r.ReadFrame(1);
  const Synthetic s(20, 1);
  EXPECT_EQ(fr.step, 100);
  EXPECT_EQ(fr.position, s.pos);
  EXPECT_EQ(fr.velocity, s.vel);
  EXPECT_EQ(fr.angular_velocity, s.omega);
  EXPECT_EQ(fr.species, s.species);
  EXPECT_EQ(fr.diameter, s.diam);
  EXPECT_THROW(r.ReadFrame(3), InputError);
  EXPECT_EQ(r.table_names(), (std::vector<std::string>{"passes"}));
  const ObservationTable t = r.ReadTable("passes");
  ASSERT_EQ(t.columns.size(), 3u);
  EXPECT_EQ(t.columns[0].name, "z");
  EXPECT_EQ(t.columns[2].name, "id");
  EXPECT_EQ(t.Real("dz"), (std::vector<double>{0.001, 0.0, -0.002}));
  EXPECT_EQ(t.Integer("id"), (std::vector<std::int64_t>{7, 8, 9}));
  EXPECT_EQ(t.columns[0].unit, "m");
  EXPECT_EQ(t.attributes.at("observer"), "wall");
  EXPECT_THROW(r.ReadTable("band"), InputError);
  // A column of a temporary table is returned by value, so a range-for over it is safe (it
  // read freed memory once; ASan in the sanitizer build would catch a regression).
  std::vector<double> seen;
  for (double v : r.ReadTable("passes").Real("dz")) seen.push_back(v);
  EXPECT_EQ(seen, (std::vector<double>{0.001, 0.0, -0.002}));
  std::int64_t id_sum = 0;
  for (std::int64_t v : r.ReadTable("passes").Integer("id")) id_sum += v;
  EXPECT_EQ(id_sum, 24);
  EXPECT_THROW(r.ReadTable("passes").Real("id"), InputError);
}

TEST(Store, ArraysAndEmptyTablesRoundTrip) {
  const fs::path dir = TempDir("arrays");
  const fs::path target = dir / "obs.h5";
  {
    StoreWriter w(target);
    FileMeta m;
    m.kind = FileKind::kExperiment;
    m.source = "{\"camera_matrix\": []}";
    w.WriteMeta(m);
    Array field;
    field.shape = {2, 3, 4, 3};
    field.unit = "m s-1";
    for (int i = 0; i < 72; ++i) field.real.push_back(0.5 * i);
    w.WriteArray("/observations/field/velocity", field);
    Array big;
    big.shape = {5000};
    big.type = ColumnType::kInt64;
    for (int i = 0; i < 5000; ++i) big.integer.push_back(i * i);
    w.WriteArray("/checkpoint/ids", big);
    ObservationTable empty;
    empty.name = "sightings";
    empty.AddInteger("first_frame", "1", {});
    empty.AddReal("x", "px", {});
    w.WriteTable(empty);
    w.Remove("/checkpoint");
    w.Commit();
  }
  EXPECT_FALSE(fs::exists(dir / "obs.xdmf"));  // no snapshots, no sidecar
  StoreReader r(target);
  EXPECT_EQ(r.meta().kind, FileKind::kExperiment);
  EXPECT_FALSE(r.has_snapshots());
  EXPECT_EQ(r.frame_count(), 0u);
  const Array a = r.ReadArray("/observations/field/velocity");
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{2, 3, 4, 3}));
  EXPECT_EQ(a.unit, "m s-1");
  EXPECT_DOUBLE_EQ(a.real[71], 35.5);
  EXPECT_FALSE(r.has_array("/checkpoint/ids"));
  const ObservationTable t = r.ReadTable("sightings");
  EXPECT_EQ(t.rows(), 0u);
  EXPECT_EQ(t.columns.size(), 2u);
  EXPECT_EQ(r.table_names(), (std::vector<std::string>{"sightings"}));  // field has no `columns`
}

TEST(Store, WriterDestroyedWithoutCommitLeavesNothing) {
  const fs::path dir = TempDir("atomic");
  const fs::path target = dir / "run.h5";
  {
    StoreWriter w(target);
    w.WriteMeta(SimMeta());
    Synthetic s(10, 0);
    w.AppendFrame(s.View(0, 0.0));
    EXPECT_TRUE(fs::exists(w.temp_path()));
    EXPECT_FALSE(fs::exists(target));
  }
  EXPECT_TRUE(fs::is_empty(dir)) << "leftover files in " << dir;
  // An existing target is left untouched by an uncommitted writer.
  { std::ofstream(target) << "old"; }
  {
    StoreWriter w(target);
    w.WriteMeta(SimMeta());
  }
  std::ifstream in(target);
  std::string content;
  in >> content;
  EXPECT_EQ(content, "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(Store, ResumeTruncatesToTheCheckpointAndEndsLikeAnUninterruptedRun) {
  const fs::path dir = TempDir("resume");
  const std::size_t n = 30;
  // Uninterrupted run: frames at steps 0, 100, ..., 500.
  WriteSample(dir / "full.h5", n, 6, /*resumable=*/true);
  EXPECT_FALSE(fs::exists(StoreWriter::PartialPath(dir / "full.h5")));
  // Interrupted: 5 frames written (steps 0..400), then "killed" (destroyed uncommitted).
  const fs::path target = dir / "run.h5";
  {
    StoreWriterOptions o;
    o.resumable = true;
    StoreWriter w(target, o);
    w.WriteMeta(SimMeta());
    for (int k = 0; k < 5; ++k) w.AppendFrame(Synthetic(n, k).View(100 * k, 1e-4 * 100 * k));
  }
  ASSERT_TRUE(fs::exists(StoreWriter::PartialPath(target)));
  ASSERT_FALSE(fs::exists(target));
  // The last checkpoint was at step 200: frames 300 and 400 are redone.
  {
    StoreWriter w = StoreWriter::Resume(target, 200);
    EXPECT_EQ(w.frame_count(), 3u);
    EXPECT_EQ(w.last_step(), 200);
    EXPECT_EQ(w.particle_count(), n);
    for (int k = 3; k < 6; ++k) w.AppendFrame(Synthetic(n, k).View(100 * k, 1e-4 * 100 * k));
    ObservationTable t;
    t.name = tables::kPasses;
    t.AddReal("z", "m", {0.01, -0.02, 0.03});
    t.AddReal("dz", "m", {0.001, 0.0, -0.002});
    t.AddInteger("id", "1", {7, 8, 9});
    t.attributes["observer"] = "wall";
    w.WriteTable(t);
    w.Commit();
  }
  EXPECT_FALSE(fs::exists(StoreWriter::PartialPath(target)));
  StoreReader a(dir / "full.h5"), b(target);
  ASSERT_EQ(a.frame_count(), b.frame_count());
  EXPECT_EQ(a.steps(), b.steps());
  EXPECT_EQ(a.times(), b.times());
  for (std::size_t i = 0; i < a.frame_count(); ++i) {
    const Frame fa = a.ReadFrame(i), fb = b.ReadFrame(i);
    EXPECT_EQ(fa.position, fb.position);
    EXPECT_EQ(fa.velocity, fb.velocity);
    EXPECT_EQ(fa.species, fb.species);
  }
  EXPECT_EQ(a.ReadTable("passes").Real("dz"), b.ReadTable("passes").Real("dz"));
  EXPECT_EQ(a.meta().source, b.meta().source);
  // Resume without a partial file: one clear line.
  try {
    StoreWriter::Resume(dir / "nothing.h5", 0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("nothing.h5.partial"));
    EXPECT_THAT(e.what(), HasSubstr("resume"));
  }
}

std::string OpenError(const fs::path& p) {
  try {
    StoreReader r(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Store, ReaderRejectsBadFilesWithOneClearLine) {
  const fs::path dir = TempDir("bad");
  // Missing.
  std::string e = OpenError(dir / "missing.h5");
  EXPECT_THAT(e, HasSubstr("missing.h5"));
  EXPECT_THAT(e, HasSubstr("no such file"));
  // Not HDF5.
  { std::ofstream(dir / "text.h5") << "this is not hdf5\n"; }
  e = OpenError(dir / "text.h5");
  EXPECT_THAT(e, HasSubstr("text.h5"));
  EXPECT_THAT(e, HasSubstr("not an HDF5 file"));
  // Truncated: a real store cut in half.
  WriteSample(dir / "good.h5", 200, 5);
  const auto size = fs::file_size(dir / "good.h5");
  fs::copy_file(dir / "good.h5", dir / "cut.h5");
  fs::resize_file(dir / "cut.h5", size / 2);
  e = OpenError(dir / "cut.h5");
  EXPECT_THAT(e, HasSubstr("cut.h5"));
  EXPECT_THAT(e, HasSubstr("truncated"));
  // Foreign: a valid HDF5 file written by someone else (plain C API), no /h5md, no /meta.
  {
    const hid_t f = H5Fcreate((dir / "foreign.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t d = 4;
    const hid_t sp = H5Screate_simple(1, &d, nullptr);
    const hid_t ds = H5Dcreate2(f, "/data", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const double v[4] = {1, 2, 3, 4};
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(ds);
    H5Sclose(sp);
    H5Fclose(f);
  }
  e = OpenError(dir / "foreign.h5");
  EXPECT_THAT(e, HasSubstr("foreign.h5"));
  EXPECT_THAT(e, HasSubstr("not a tumbler file"));
  // Foreign H5MD (has /h5md, no /meta).
  {
    const hid_t f = H5Fcreate((dir / "other_h5md.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t g = H5Gcreate2(f, "/h5md", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t two = 2;
    const hid_t sp = H5Screate_simple(1, &two, nullptr);
    const hid_t a = H5Acreate2(g, "version", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    const int ver[2] = {1, 1};
    H5Awrite(a, H5T_NATIVE_INT, ver);
    H5Aclose(a);
    H5Sclose(sp);
    H5Gclose(g);
    H5Fclose(f);
  }
  e = OpenError(dir / "other_h5md.h5");
  EXPECT_THAT(e, HasSubstr("other_h5md.h5"));
  EXPECT_THAT(e, HasSubstr("/meta"));
  for (const std::string& msg : {e}) EXPECT_EQ(msg.find('\n'), std::string::npos);
}

TEST(Store, XdmfSidecarNamesEveryFrameAndAttribute) {
  const fs::path dir = TempDir("xdmf");
  WriteSample(dir / "run.h5", 7, 3);
  std::ifstream in(dir / "run.xdmf");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string x = ss.str();
  EXPECT_THAT(x, HasSubstr("CollectionType=\"Temporal\""));
  // Xdmf3's hyperslab form for the time series (frame 1 of 3, 7 beads), whole datasets for the
  // time-independent elements, the ids as the vertex cells.
  EXPECT_THAT(x, HasSubstr("run.h5:/particles/all/position/value|1 0 0:1 1 1:1 7 3:3 7 3"));
  EXPECT_THAT(x, Not(HasSubstr("ItemType=\"HyperSlab\"")));
  EXPECT_THAT(x, HasSubstr("Name=\"velocity\""));
  EXPECT_THAT(x, HasSubstr("Name=\"diameter\""));
  EXPECT_THAT(x, HasSubstr("Name=\"species\""));
  EXPECT_THAT(x, HasSubstr("Name=\"id\""));
  EXPECT_THAT(x, HasSubstr("run.h5:/particles/all/species</DataItem>"));
  EXPECT_THAT(x, HasSubstr("<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"7\" NodesPerElement=\"1\">\n"
                           "     <DataItem Dimensions=\"7\" NumberType=\"Int\" Precision=\"8\" "
                           "Format=\"HDF\">run.h5:/particles/all/id"));
  EXPECT_THAT(x, HasSubstr("<Time Value=\"0.02\"/>"));  // the shortest text of the stored double
  int grids = 0;
  for (std::size_t p = x.find("GridType=\"Uniform\""); p != std::string::npos;
       p = x.find("GridType=\"Uniform\"", p + 1))
    ++grids;
  EXPECT_EQ(grids, 3);
}

TEST(Store, MisuseIsAProgrammingError) {
  const fs::path dir = TempDir("misuse");
  StoreWriter w(dir / "x.h5");
  Synthetic s(5, 0);
  w.AppendFrame(s.View(10, 0.0));
  EXPECT_THROW(w.AppendFrame(s.View(10, 0.0)), std::invalid_argument);  // step not increasing
  Synthetic s6(6, 1);
  EXPECT_THROW(w.AppendFrame(s6.View(20, 0.0)), std::invalid_argument);  // N changed
  EXPECT_THROW(w.WriteArray("/meta/x", Array{}), std::invalid_argument);
  ObservationTable bad;
  bad.name = "band";
  bad.AddReal("center", "m", {1.0, 2.0});
  bad.AddReal("sigma", "m", {1.0});
  EXPECT_THROW(w.WriteTable(bad), InputError);
  w.Discard();
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(Store, TimeIndependentElementsAreStoredOnceAndMustNotChange) {
  const fs::path dir = TempDir("fixed");
  StoreWriter w(dir / "run.h5");
  w.WriteMeta(SimMeta());
  Synthetic s(6, 0);
  w.AppendFrame(s.View(0, 0.0));
  Synthetic later(6, 1);  // same species and diameters, other positions: fine
  w.AppendFrame(later.View(10, 0.1));
  Synthetic changed(6, 2);
  changed.species[3] = 7;
  EXPECT_THROW(w.AppendFrame(changed.View(20, 0.2)), std::invalid_argument);
  Synthetic grown(6, 2);
  grown.diam[0] *= 1.0000001;
  EXPECT_THROW(w.AppendFrame(grown.View(20, 0.2)), std::invalid_argument);
  w.Commit();
  StoreReader r(dir / "run.h5");
  EXPECT_EQ(r.frame_count(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {  // every frame reads the stored ones
    EXPECT_EQ(r.ReadFrame(i).species, s.species);
    EXPECT_EQ(r.ReadFrame(i).diameter, s.diam);
  }
}

TEST(Store, MetaNumbersAreTypedAttributesAndReadBackExactly) {
  const fs::path dir = TempDir("meta_types");
  FileMeta m = SimMeta();
  m.extra["dt"] = 1e-5;
  m.extra["diameter"] = 0.04;
  m.extra["level"] = std::nan("");
  m.extra["seed"] = std::uint64_t{11};
  m.extra["big_seed"] = std::uint64_t{18446744073709551615ull};  // beyond int64: kept as text
  m.extra["particles"] = 2400;
  {
    StoreWriter w(dir / "m.h5");
    w.WriteMeta(m);
    w.Commit();
  }
  const hid_t f = H5Fopen((dir / "m.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t g = H5Gopen2(f, "/meta", H5P_DEFAULT);
  EXPECT_EQ(RawType(g, "dt").cls, H5T_FLOAT);
  EXPECT_TRUE(RawType(g, "dt").scalar);
  EXPECT_EQ(RawType(g, "seed").cls, H5T_INTEGER);
  EXPECT_EQ(RawType(g, "particles").cls, H5T_INTEGER);
  EXPECT_EQ(RawType(g, "contact_pair").cls, H5T_STRING);
  EXPECT_EQ(RawType(g, "big_seed").cls, H5T_STRING);
  double dt = 0;
  const hid_t a = H5Aopen(g, "dt", H5P_DEFAULT);
  ASSERT_GE(H5Aread(a, H5T_NATIVE_DOUBLE, &dt), 0);
  EXPECT_EQ(dt, 1e-5);
  H5Aclose(a);
  H5Gclose(g);
  H5Fclose(f);
  StoreReader r(dir / "m.h5");
  EXPECT_EQ(r.meta().extra, m.extra);  // NaN included (compared bitwise)
  EXPECT_EQ(r.meta().extra.at("dt").ToText(), "1e-05");
  EXPECT_EQ(r.meta().extra.at("diameter").ToText(), "0.04");
  EXPECT_EQ(r.meta().extra.at("big_seed").ToText(), "18446744073709551615");
  EXPECT_EQ(r.meta().extra.at("particles").Integer(), 2400);
}

TEST(Store, BooleanAndNanMeaningColumnsRoundTripAndBadUnitsAreRefused) {
  const fs::path dir = TempDir("columns");
  ObservationTable t;
  t.name = "free_surface";
  t.AddReal("angle", "rad", {0.4, std::nan(""), 0.39}).nan_meaning = "no plane fit on this frame";
  t.AddBool("ok", {1, 0, 5});
  t.AddReal("surface_vx", "m s-1", {-0.1, 0.0, -0.2});
  {
    StoreWriter w(dir / "t.h5");
    w.WriteMeta(SimMeta());
    w.WriteTable(t);
    ObservationTable bad = t;
    bad.name = "bad";
    bad.columns[2].unit = "m/s";
    EXPECT_THROW(w.WriteTable(bad), InputError);
    w.Commit();
  }
  // The boolean column is an HDF5 enum {FALSE = 0, TRUE = 1} over 8-bit integers (h5py: bool).
  const hid_t f = H5Fopen((dir / "t.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t ds = H5Dopen2(f, "/observations/free_surface/ok", H5P_DEFAULT);
  const hid_t type = H5Dget_type(ds);
  EXPECT_EQ(H5Tget_class(type), H5T_ENUM);
  EXPECT_EQ(H5Tget_size(type), 1u);
  EXPECT_EQ(H5Tget_nmembers(type), 2);
  char name[16];
  std::int8_t v = 1;
  ASSERT_GE(H5Tenum_nameof(type, &v, name, sizeof name), 0);
  EXPECT_STREQ(name, "TRUE");
  H5Tclose(type);
  EXPECT_FALSE(H5Aexists(ds, "unit") > 0);
  H5Dclose(ds);
  const hid_t angle = H5Dopen2(f, "/observations/free_surface/angle", H5P_DEFAULT);
  EXPECT_EQ(RawStringAttr(angle, "nan_meaning"), "no plane fit on this frame");
  EXPECT_TRUE(RawType(angle, "unit").fixed);
  H5Dclose(angle);
  H5Fclose(f);
  StoreReader r(dir / "t.h5");
  const ObservationTable back = r.ReadTable("free_surface");
  EXPECT_EQ(back.Find("ok")->type, ColumnType::kBool);
  EXPECT_EQ(back.Integer("ok"), (std::vector<std::int64_t>{1, 0, 1}));
  EXPECT_EQ(back.Find("angle")->nan_meaning, "no plane fit on this frame");
  EXPECT_TRUE(std::isnan(back.Real("angle")[1]));
  EXPECT_EQ(back.Find("surface_vx")->unit, "m s-1");
}

TEST(Store, UnitGrammarOfTheH5mdUnitsModule) {
  for (const char* ok : {"", "m", "s", "m s-1", "rad s-1", "nm+3", "um+2 s-1", "60 s", "10+3 m", "1", "px", "px+2",
                         "px frame-1", "kg m-3", "0.5 m"})
    EXPECT_TRUE(IsH5mdUnit(ok)) << ok;
  for (const char* bad : {"m/s", "px^2", "m2", "m s^-1", " m", "m  s", "m s-0", "m m", "s 60", "1e-3 m", "m_s", "m+"})
    EXPECT_FALSE(IsH5mdUnit(bad)) << bad;
  std::string why;
  EXPECT_FALSE(IsH5mdUnit("m/s", &why));
  EXPECT_THAT(why, HasSubstr("m/s"));
}

// A file written by tumbler 0.1.0 before the typed layout (tests/data/store_v1/run.h5, made by
// `tumbler sim tests/data/store_v1/scene.toml` at that version): species and diameter per frame,
// no id, /meta numbers as 17-digit text, `ok` as int64.
fs::path OldRun() { return fs::path(TUMBLER_SOURCE_DIR) / "tests/data/store_v1/run.h5"; }

TEST(Store, ReadsFilesWrittenBeforeTheTypedLayout) {
  StoreReader r(OldRun());
  ASSERT_TRUE(r.has_snapshots());
  EXPECT_EQ(r.frame_count(), 4u);
  EXPECT_EQ(r.particle_count(), 121u);
  const Frame f0 = r.ReadFrame(0), f3 = r.ReadFrame(3);
  EXPECT_EQ(f0.species.size(), 121u);
  EXPECT_EQ(f0.species, f3.species);
  EXPECT_EQ(f3.diameter.size(), 121u);
  const MetaValue& dt = r.meta().extra.at("dt");
  EXPECT_TRUE(dt.is_text());
  EXPECT_EQ(dt.text(), "1.0000000000000001e-05");
  EXPECT_EQ(dt.Number(), 1e-5);
  EXPECT_EQ(dt.Display(), "1e-05");
  EXPECT_EQ(r.meta().extra.at("tumbler.diameter").Display(), "0.02");
  EXPECT_EQ(r.meta().extra.at("tracer_id").Integer(), 120);
  const ObservationTable fs_t = r.ReadTable("free_surface");
  EXPECT_EQ(fs_t.Find("ok")->type, ColumnType::kInt64);
  EXPECT_EQ(fs_t.Find("surface_vx")->unit, "m s-1");  // 'm/s' in the file, read in the grammar
}

TEST(Store, ResumeContinuesAFileInItsOwnLayout) {
  const fs::path dir = TempDir("resume_old");
  const fs::path target = dir / "run.h5";
  fs::copy_file(OldRun(), StoreWriter::PartialPath(target));
  std::vector<std::int64_t> steps;
  Frame last;
  {
    const StoreReader old(OldRun());
    steps = old.steps();
    last = old.ReadFrame(old.frame_count() - 1);
  }
  {
    StoreWriter w = StoreWriter::Resume(target, steps[2]);  // drop the last frame, then redo it
    EXPECT_EQ(w.frame_count(), 3u);
    w.AppendFrame(last.view());
    w.Commit();
  }
  StoreReader r(target);
  EXPECT_EQ(r.steps(), steps);
  EXPECT_EQ(r.ReadFrame(3).position, last.position);
  EXPECT_EQ(r.ReadFrame(3).species, last.species);
  const hid_t f = H5Fopen(target.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_EQ(RawDims(f, "/particles/all/species/value"), (std::vector<hsize_t>{4, 121}));  // still per frame
  EXPECT_EQ(RawDims(f, "/particles/all/id"), (std::vector<hsize_t>{121}));                // added
  H5Fclose(f);
  std::ifstream in(dir / "run.xdmf");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_THAT(ss.str(), HasSubstr("run.h5:/particles/all/species/value|3 0:1 1:1 121:4 121"));
}

}  // namespace
}  // namespace tumbler
