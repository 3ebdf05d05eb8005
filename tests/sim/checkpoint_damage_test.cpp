// A damaged checkpoint is refused with one InputError naming the file and the array, before
// any of its values is used or sized for: out-of-range pair partners and counts (a segfault
// before), NaN positions (a NaN run before), a dataset declaring 2^40 values (a huge
// allocation before), and inconsistent scalars.
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include "tumbler/core/error.h"
#include "tumbler/core/store.h"
#include "tumbler/sim/checkpoint.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

const char* kScene = R"(seed = 3
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"
diameter = 0.02
rpm = 30.0
fill = 0.3
[particles]
diameter = 0.002
[fill]
settle_speed = 0.02
settle_max_time = 0.04
[integration]
steps_per_collision = 10
duration = 0.02
[output]
snapshot_interval = 0.004
checkpoint_interval = 0.005
)";

const char* kArrays[] = {"x",          "v",           "omega",          "force",
                         "torque",     "id",          "pairs_start",    "pairs_partner",
                         "pairs_zeta", "wall_slot",   "wall_primitive", "wall_zeta",
                         "x_at_build", "scalars_int", "scalars_real",   "species"};

class CheckpointDamage : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest runs the tests of this fixture side by side.
    dir_ = fs::path(TUMBLER_TEST_TMP) /
           ("checkpoint_damage_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    scene_ = ParseScene(kScene, "tiny.toml");
    RunOptions part;
    part.output = dir_ / "run.h5";
    part.stop_after_checkpoints = 1;
    RunScene(scene_, part);
    good_ = CheckpointPath(part.output);
    ASSERT_TRUE(fs::exists(good_));
    built_ = BuildScene(scene_, 1);
  }

  // A copy of the good checkpoint with array `name` changed by `edit`.
  fs::path Damaged(const std::string& name, const std::function<void(Array&)>& edit) {
    const fs::path out = dir_ / ("bad_" + name + ".checkpoint");
    StoreReader r(good_);
    StoreWriterOptions o;
    o.write_xdmf = false;
    StoreWriter w(out, o);
    w.WriteMeta(r.meta());
    for (const char* a : kArrays) {
      Array v = r.ReadArray(std::string("/checkpoint/") + a);
      if (name == a) edit(v);
      w.WriteArray(std::string("/checkpoint/") + a, v);
    }
    w.Commit();
    return out;
  }

  // Expects ReadCheckpoint to throw an InputError whose message names `what`.
  void ExpectRefused(const fs::path& file, const std::string& what) {
    State s;
    RunBookkeeping b;
    try {
      ReadCheckpoint(file, scene_.source_text, built_.model, &s, &b);
      ADD_FAILURE() << file << ": accepted";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr(file.filename().string()));
      EXPECT_THAT(e.what(), ::testing::HasSubstr(what));
    }
  }

  fs::path dir_, good_;
  Scene scene_;
  BuiltScene built_;
};

TEST_F(CheckpointDamage, GoodCheckpointIsRead) {
  State s;
  RunBookkeeping b;
  ReadCheckpoint(good_, scene_.source_text, built_.model, &s, &b);
  EXPECT_EQ(s.n, built_.model.n);
  EXPECT_GT(s.pairs.partner.size(), 0u);
  // A copy without change passes too (so the failures below come from the damage).
  ReadCheckpoint(Damaged("x", [](Array&) {}), scene_.source_text, built_.model, &s, &b);
}

TEST_F(CheckpointDamage, PartnerOutOfRange) {
  ExpectRefused(Damaged("pairs_partner", [](Array& a) { a.integer[a.integer.size() / 2] = 1 << 30; }), "pairs_partner");
}

TEST_F(CheckpointDamage, PartnerBelowItsRow) {
  ExpectRefused(Damaged("pairs_partner", [](Array& a) { a.integer[0] = 0; }), "pairs_partner");
}

TEST_F(CheckpointDamage, PairCountsInconsistent) {
  ExpectRefused(Damaged("pairs_start", [](Array& a) { a.integer.back() += 7; }), "pairs_");
  ExpectRefused(Damaged("pairs_start", [](Array& a) { a.integer.back() = 2000000000; }), "pairs_start");
  ExpectRefused(Damaged("pairs_start", [](Array& a) { a.integer[3] = -5; }), "pairs_start");
}

TEST_F(CheckpointDamage, NanPositionIsRefused) {
  ExpectRefused(Damaged("x", [](Array& a) { a.real[7] = std::nan(""); }), "/checkpoint/x: value 7 is nan");
  ExpectRefused(Damaged("v", [](Array& a) { a.real[0] = INFINITY; }), "/checkpoint/v");
}

TEST_F(CheckpointDamage, WallPrimitiveOutOfRange) {
  ExpectRefused(Damaged("wall_primitive",
                        [](Array& a) {
                          if (!a.integer.empty())
                            a.integer[0] = 99;
                          else
                            a.integer = {99}, a.shape = {1};
                        }),
                "wall_");
}

TEST_F(CheckpointDamage, ScalarsOutOfRange) {
  ExpectRefused(Damaged("scalars_int", [](Array& a) { a.integer[1] = -3; }), "scalars_int");  // n_moving
  ExpectRefused(Damaged("scalars_real", [](Array& a) { a.real[0] = std::nan(""); }), "scalars_real");
}

// A dataset that declares 2^40 partners (chunked, nothing stored: a few bytes on disk) is
// refused from its shape, before anything is allocated for it.
TEST_F(CheckpointDamage, HugeDeclaredArrayIsRefusedBeforeAllocating) {
  const fs::path bad = Damaged("species", [](Array&) {});
  const hid_t f = H5Fopen(bad.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Ldelete(f, "/checkpoint/pairs_partner", H5P_DEFAULT), 0);
  const hsize_t dims = hsize_t(1) << 40, chunk = 1024;
  const hid_t space = H5Screate_simple(1, &dims, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &chunk);
  const hid_t ds = H5Dcreate2(f, "/checkpoint/pairs_partner", H5T_STD_I64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  ASSERT_GE(ds, 0);
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(f);
  ExpectRefused(bad, "pairs_partner: 1099511627776 values");
}

}  // namespace
}  // namespace tumbler::sim
