// docs/scenes.md against the scene loader. The loader refuses an unknown key with the list of
// the keys its table accepts ("unknown key (expected one of: a, b, c)"), so planting one
// unknown key in each table of a few probe scenes gives every key the loader reads, table by
// table and shape by shape. Then:
//  - every such key has a row in the key table of its section of docs/scenes.md;
//  - every row of those key tables names a key the loader accepts;
//  - every ```toml block of docs/scenes.md is a complete scene that loads and builds.
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

constexpr const char* kProbeKey = "zz_not_a_key";

const char* kMaterial = R"([material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
)";

// A tumbler scene of each shape, with every optional table.
std::string TumblerProbe(const std::string& shape_keys) {
  return std::string(kMaterial) + "[tumbler]\n" + shape_keys + R"(wall = "smooth"
rpm = 30.0
fill = 0.3
[particles]
diameter = 0.002
band = [-0.004, 0.004]
tracer_diameter = 0.002
[fill]
packing_fraction = 0.6
[integration]
steps_per_collision = 10
rotations = 1.0
[observe]
passes = true
residence = true
field = { bin = 1.3, every = 100 }
band_rotations = [0, 1]
sections = [0.0]
[output]
snapshot_interval = 0.05
)";
}

const std::vector<std::string> kShapes = {
    "shape = \"sphere\"\ndiameter = 0.04\n",
    "shape = \"cylinder\"\ndiameter = 0.04\nwidth = 0.03\n",
    "shape = \"double-cone\"\nequator_diameter = 0.05\npole_diameter = 0.02\nwidth = 0.04\n",
};

// An explicit scene with one wall of each type (the particle at the origin is inside all).
const std::string kExplicitProbe = std::string(kMaterial) + R"([integration]
dt = 2e-6
duration = 0.001
[[particle]]
position = [0.0, 0.0, 0.0]
diameter = 0.002
[[wall]]
type = "plane"
point = [0.0, -0.01, 0.0]
normal = [0.0, 1.0, 0.0]
[[wall]]
type = "sphere"
diameter = 0.05
[[wall]]
type = "cylinder"
diameter = 0.05
width = 0.02
[[wall]]
type = "double-cone"
equator_diameter = 0.05
pole_diameter = 0.02
width = 0.04
[output]
snapshot_interval = 1e-4
)";

// `text` with the probe key inserted after the k-th (0-based) occurrence of `after`
// ("" = at the very top).
std::string Plant(std::string text, const std::string& after, int k = 0) {
  const std::string line = std::string(kProbeKey) + " = 1\n";
  if (after.empty()) return line + text;
  std::size_t pos = 0;
  for (int i = 0; i <= k; ++i) {
    pos = text.find(after, i == 0 ? 0 : pos + 1);
    if (pos == std::string::npos) ADD_FAILURE() << "probe anchor not found: " << after;
    if (pos == std::string::npos) return text;
  }
  text.insert(pos + after.size(), line);
  return text;
}

// The keys the loader lists when it refuses the probe key, or a test failure.
std::set<std::string> KeysListed(const std::string& text, const std::string& what) {
  std::string msg;
  try {
    ParseScene(text, "probe.toml");
  } catch (const InputError& e) {
    msg = e.what();
  }
  const std::regex re(std::string(kProbeKey) + R"(: unknown key \(expected one of: ([^)]*)\))");
  std::smatch m;
  if (!std::regex_search(msg, m, re)) {
    ADD_FAILURE() << what << ": the loader did not refuse the probe key with its list of keys; it said: '" << msg
                  << "'";
    return {};
  }
  std::set<std::string> keys;
  std::stringstream ss(m[1].str());
  std::string k;
  while (std::getline(ss, k, ',')) {
    const std::size_t b = k.find_first_not_of(' ');
    if (b != std::string::npos) keys.insert(k.substr(b));
  }
  return keys;
}

// Loader keys per scenes.md section heading.
std::map<std::string, std::set<std::string>> LoaderKeys() {
  std::map<std::string, std::set<std::string>> out;
  auto add = [&](const std::string& section, const std::string& text, const std::string& what) {
    const std::set<std::string> keys = KeysListed(text, what);
    out[section].insert(keys.begin(), keys.end());
  };
  for (const std::string& shape : kShapes) {
    const std::string t = TumblerProbe(shape);
    add("## Top-level keys", Plant(t, ""), "top level (tumbler scene)");
    add("## `[material]`", Plant(t, "[material]\n"), "[material]");
    add("## `[tumbler]`", Plant(t, "[tumbler]\n"), "[tumbler] " + shape);
    add("## `[particles]`", Plant(t, "[particles]\n"), "[particles]");
    add("## `[fill]`", Plant(t, "[fill]\n"), "[fill]");
    add("## `[integration]`", Plant(t, "[integration]\n"), "[integration]");
    add("## `[observe]`", Plant(t, "[observe]\n"), "[observe]");
    std::string field = t;
    field.replace(field.find("every = 100 }"), 13, std::string("every = 100, ") + kProbeKey + " = 1 }");
    add("### `[observe.field]`", field, "[observe] field");
    for (const std::string name : {"passes", "residence"}) {
      std::string sub = t;
      sub.replace(sub.find(name + " = true"), name.size() + 7, name + " = { " + kProbeKey + " = 1 }");
      add("### `[observe." + name + "]`", sub, "[observe] " + name);
    }
    add("## `[output]`", Plant(t, "[output]\n"), "[output]");
  }
  add("## Top-level keys", Plant(kExplicitProbe, ""), "top level (explicit scene)");
  add("## `[[particle]]`", Plant(kExplicitProbe, "[[particle]]\n"), "[[particle]]");
  for (int w = 0; w < 4; ++w)
    add("## `[[wall]]`", Plant(kExplicitProbe, "[[wall]]\n", w), "[[wall]] #" + std::to_string(w));
  return out;
}

std::string ReadDoc() {
  const std::string path = std::string(TUMBLER_SOURCE_DIR) + "/docs/scenes.md";
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << "cannot read " << path;
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string l;
  while (std::getline(ss, l)) lines.push_back(l);
  return lines;
}

// The keys named in the first column of the "| key |" table of the section under `heading`
// (the section runs to the next heading outside a code block).
std::set<std::string> DocKeys(const std::vector<std::string>& lines, const std::string& heading) {
  std::size_t i = 0;
  while (i < lines.size() && lines[i] != heading) ++i;
  if (i == lines.size()) {
    ADD_FAILURE() << "docs/scenes.md has no heading line '" << heading << "'";
    return {};
  }
  std::set<std::string> keys;
  bool in_code = false, in_table = false, seen_table = false;
  for (++i; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.rfind("```", 0) == 0) in_code = !in_code;
    if (in_code) continue;
    if (l.rfind("#", 0) == 0) break;
    if (!seen_table && l.rfind("| key |", 0) == 0) {
      in_table = seen_table = true;
      continue;
    }
    if (!in_table) continue;
    if (l.rfind("|", 0) != 0) {
      in_table = false;
      continue;
    }
    const std::size_t a = l.find('`'), b = a == std::string::npos ? a : l.find('`', a + 1);
    const std::size_t bar = l.find('|', 1);
    if (a != std::string::npos && b != std::string::npos && a < bar) keys.insert(l.substr(a + 1, b - a - 1));
  }
  if (!seen_table) ADD_FAILURE() << "docs/scenes.md: the section '" << heading << "' has no '| key |' table";
  return keys;
}

TEST(SceneDoc, EveryLoaderKeyIsDocumented) {
  const std::vector<std::string> lines = Lines(ReadDoc());
  const auto loader = LoaderKeys();
  ASSERT_EQ(loader.size(), 13u);  // the 13 sections probed
  std::size_t total = 0;
  for (const auto& [heading, keys] : loader) {
    ASSERT_FALSE(keys.empty()) << heading;
    const std::set<std::string> doc = DocKeys(lines, heading);
    for (const std::string& k : keys) {
      ++total;
      EXPECT_TRUE(doc.count(k)) << "docs/scenes.md: section '" << heading << "' has no row for the key `" << k
                                << "` that the loader accepts";
    }
  }
  EXPECT_GE(total, 75u);  // 83 today; a probe that stopped seeing keys would show here
}

TEST(SceneDoc, NoDocumentedKeyIsUnknownToTheLoader) {
  const std::vector<std::string> lines = Lines(ReadDoc());
  for (const auto& [heading, keys] : LoaderKeys()) {
    for (const std::string& k : DocKeys(lines, heading))
      EXPECT_TRUE(keys.count(k)) << "docs/scenes.md: section '" << heading << "' documents `" << k
                                 << "`, which the loader does not accept there";
  }
}

TEST(SceneDoc, ExampleScenesLoad) {
  const std::vector<std::string> lines = Lines(ReadDoc());
  std::vector<std::string> blocks;
  std::string cur;
  bool in = false;
  for (const std::string& l : lines) {
    if (!in && l == "```toml") {
      in = true;
      cur.clear();
    } else if (in && l == "```") {
      in = false;
      blocks.push_back(cur);
    } else if (in) {
      cur += l + "\n";
    }
  }
  ASSERT_EQ(blocks.size(), 2u) << "docs/scenes.md: expected two example scenes (```toml blocks)";
  int explicit_scenes = 0, tumbler_scenes = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const std::string name = "docs/scenes.md example " + std::to_string(k + 1);
    try {
      const Scene s = ParseScene(blocks[k], name);
      const BuiltScene b = BuildScene(s, 1);
      EXPECT_GT(b.model.n, 0) << name;
      (s.is_tumbler() ? tumbler_scenes : explicit_scenes) += 1;
    } catch (const InputError& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_EQ(explicit_scenes, 1);
  EXPECT_EQ(tumbler_scenes, 1);
}

}  // namespace
}  // namespace tumbler::sim
