#include "tumbler/sim/liggghts_import.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <string_view>
#include <system_error>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tumbler/core/error.h"
#include "tumbler/core/input_file.h"
#include "tumbler/core/step_time.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

std::string Where(const fs::path& file, int line) { return fmt::format("{}:{}", file.string(), line); }

// Reads lines and tracks the byte offset and the line number.
class LineReader {
 public:
  LineReader(const fs::path& file, std::uint64_t offset, int line) : file_(file), line_(line - 1) {
    in_.open(file, std::ios::binary);
    if (!in_) throw InputError(fmt::format("{}: cannot open", file.string()));
    if (offset > 0) in_.seekg(static_cast<std::streamoff>(offset));
    offset_ = offset;
  }
  // Next line (without '\n' / '\r'); false at end of file.
  bool Next(std::string& s) {
    line_start_ = offset_;
    if (!std::getline(in_, s)) return false;
    offset_ += s.size() + 1;
    ++line_;
    if (!s.empty() && s.back() == '\r') s.pop_back();
    return true;
  }
  // Next line or InputError "<file>:<line>: unexpected end of file, expected <what>".
  void Require(std::string& s, std::string_view what) {
    if (!Next(s)) {
      throw InputError(fmt::format("{}: unexpected end of file, expected {}", Where(file_, line_ + 1), what));
    }
  }
  int line() const { return line_; }
  std::uint64_t line_start() const { return line_start_; }
  const fs::path& file() const { return file_; }
  InputError Error(const std::string& what) const { return InputError(Where(file_, line_) + ": " + what); }

 private:
  fs::path file_;
  std::ifstream in_;
  std::uint64_t offset_ = 0, line_start_ = 0;
  int line_ = 0;
};

bool StartsWith(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> Split(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const std::size_t j = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > j) out.push_back(s.substr(j, i - j));
  }
  return out;
}

template <typename T>
bool ParseNumber(std::string_view s, T* v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

std::int64_t ParseInt(LineReader& r, std::string_view s, std::string_view what) {
  std::int64_t v = 0;
  if (!ParseNumber(Trim(s), &v)) {
    throw r.Error(fmt::format("expected {} (an integer), got '{}'", what, Trim(s)));
  }
  return v;
}

// The header of one frame, after "ITEM: TIMESTEP" was read.
struct Header {
  std::int64_t timestep = 0;
  std::int64_t atoms = 0;
  double box[3][2] = {{0, 0}, {0, 0}, {0, 0}};
  std::vector<std::string> columns;
};

Header ReadHeader(LineReader& r) {
  Header h;
  std::string s;
  r.Require(s, "the timestep");
  h.timestep = ParseInt(r, s, "the timestep");
  r.Require(s, "'ITEM: NUMBER OF ATOMS'");
  if (!StartsWith(s, "ITEM: NUMBER OF ATOMS")) throw r.Error("expected 'ITEM: NUMBER OF ATOMS', got '" + s + "'");
  r.Require(s, "the number of atoms");
  h.atoms = ParseInt(r, s, "the number of atoms");
  if (h.atoms < 0) throw r.Error(fmt::format("expected a number of atoms >= 0, got {}", h.atoms));
  r.Require(s, "'ITEM: BOX BOUNDS'");
  if (!StartsWith(s, "ITEM: BOX BOUNDS")) throw r.Error("expected 'ITEM: BOX BOUNDS ...', got '" + s + "'");
  if (s.find("xy") != std::string::npos) throw r.Error("triclinic boxes are not supported");
  for (int a = 0; a < 3; ++a) {
    r.Require(s, "a box bounds line 'lo hi'");
    const auto f = Split(s);
    if (f.size() < 2 || !ParseNumber(f[0], &h.box[a][0]) || !ParseNumber(f[1], &h.box[a][1])) {
      throw r.Error("expected box bounds 'lo hi' (two numbers), got '" + s + "'");
    }
  }
  r.Require(s, "'ITEM: ATOMS <columns>'");
  if (!StartsWith(s, "ITEM: ATOMS")) throw r.Error("expected 'ITEM: ATOMS <columns>', got '" + s + "'");
  for (auto c : Split(std::string_view(s).substr(11))) h.columns.emplace_back(c);
  return h;
}

int FindColumn(const std::vector<std::string>& cols, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    const auto it = std::find(cols.begin(), cols.end(), n);
    if (it != cols.end()) return static_cast<int>(it - cols.begin());
  }
  return -1;
}

}  // namespace

std::int32_t SpeciesOfLiggghtsType(int type) {
  switch (type) {
    case 1:
      return 0;
    case 2:
      return -1;
    case 3:
      return 1;
    case 4:
      return 2;
    default:
      return type - 2;
  }
}

std::vector<DumpFrameRef> IndexDumps(const std::vector<fs::path>& files) {
  std::vector<DumpFrameRef> refs;
  for (const fs::path& file : files) {
    if (fs::is_directory(file)) throw InputError(fmt::format("{}: is a folder, expected a dump file", file.string()));
    LineReader r(file, 0, 1);
    std::string s;
    bool any = false;
    while (r.Next(s)) {
      if (Trim(s).empty()) continue;
      if (!StartsWith(s, "ITEM: TIMESTEP")) {
        throw r.Error("expected 'ITEM: TIMESTEP' (a LIGGGHTS/LAMMPS text dump), got '" + s.substr(0, 60) + "'");
      }
      DumpFrameRef ref;
      ref.file = file;
      ref.offset = r.line_start();
      ref.line = r.line();
      const Header h = ReadHeader(r);
      ref.timestep = h.timestep;
      ref.atoms = h.atoms;
      for (std::int64_t k = 0; k < h.atoms; ++k) r.Require(s, fmt::format("{} atom rows", h.atoms));
      refs.push_back(ref);
      any = true;
    }
    if (!any) throw InputError(fmt::format("{}: empty file, expected a LIGGGHTS text dump", file.string()));
  }
  std::stable_sort(refs.begin(), refs.end(),
                   [](const DumpFrameRef& a, const DumpFrameRef& b) { return a.timestep < b.timestep; });
  for (std::size_t k = 1; k < refs.size(); ++k) {
    if (refs[k].timestep == refs[k - 1].timestep) {
      throw InputError(fmt::format("{} and {}: timestep {} appears twice", Where(refs[k - 1].file, refs[k - 1].line),
                                   Where(refs[k].file, refs[k].line), refs[k].timestep));
    }
  }
  return refs;
}

DumpFrame ReadDumpFrame(const DumpFrameRef& ref) {
  LineReader r(ref.file, ref.offset, ref.line);
  std::string s;
  r.Require(s, "'ITEM: TIMESTEP'");
  if (!StartsWith(s, "ITEM: TIMESTEP")) throw r.Error("expected 'ITEM: TIMESTEP', got '" + s + "'");
  const Header h = ReadHeader(r);
  const int header_line = r.line();
  auto missing = [&](const char* what) {
    return InputError(fmt::format("{}: ITEM: ATOMS has no column {} (columns: {})", Where(ref.file, header_line), what,
                                  fmt::join(h.columns, " ")));
  };
  const int c_id = FindColumn(h.columns, {"id"});
  const int c_type = FindColumn(h.columns, {"type"});
  int c_x[3] = {FindColumn(h.columns, {"x", "xu"}), FindColumn(h.columns, {"y", "yu"}),
                FindColumn(h.columns, {"z", "zu"})};
  if (c_id < 0) throw missing("'id'");
  if (c_type < 0) throw missing("'type'");
  if (c_x[0] < 0 || c_x[1] < 0 || c_x[2] < 0) throw missing("'x y z' (or 'xu yu zu')");
  const int c_v[3] = {FindColumn(h.columns, {"vx"}), FindColumn(h.columns, {"vy"}), FindColumn(h.columns, {"vz"})};
  const int c_w[3] = {FindColumn(h.columns, {"omegax"}), FindColumn(h.columns, {"omegay"}),
                      FindColumn(h.columns, {"omegaz"})};
  const int c_r = FindColumn(h.columns, {"radius"});
  const int c_d = c_r < 0 ? FindColumn(h.columns, {"diameter"}) : -1;
  const bool has_v = c_v[0] >= 0 && c_v[1] >= 0 && c_v[2] >= 0;
  const bool has_w = c_w[0] >= 0 && c_w[1] >= 0 && c_w[2] >= 0;
  const bool has_r = c_r >= 0 || c_d >= 0;

  const std::size_t n = static_cast<std::size_t>(h.atoms);
  std::vector<std::int64_t> id(n);
  std::vector<int> type(n);
  std::vector<double> x(3 * n), v(has_v ? 3 * n : 0), w(has_w ? 3 * n : 0), rad(has_r ? n : 0);
  const std::size_t ncol = h.columns.size();
  for (std::size_t k = 0; k < n; ++k) {
    r.Require(s, fmt::format("{} atom rows (got {})", n, k));
    const auto f = Split(s);
    if (f.size() != ncol) {
      throw r.Error(fmt::format("expected {} columns ({}), got {}", ncol, fmt::join(h.columns, " "), f.size()));
    }
    auto num = [&](int c) {
      double val = 0.0;
      if (!ParseNumber(f[c], &val) || !std::isfinite(val)) {
        throw r.Error(fmt::format("column {}: expected a finite number, got '{}'", h.columns[c], f[c]));
      }
      return val;
    };
    if (!ParseNumber(f[c_id], &id[k])) throw r.Error(fmt::format("column id: expected an integer, got '{}'", f[c_id]));
    if (!ParseNumber(f[c_type], &type[k]) || type[k] < 1) {
      throw r.Error(fmt::format("column type: expected an integer >= 1, got '{}'", f[c_type]));
    }
    for (int a = 0; a < 3; ++a) x[3 * k + a] = num(c_x[a]);
    if (has_v)
      for (int a = 0; a < 3; ++a) v[3 * k + a] = num(c_v[a]);
    if (has_w)
      for (int a = 0; a < 3; ++a) w[3 * k + a] = num(c_w[a]);
    if (has_r) rad[k] = c_r >= 0 ? num(c_r) : 0.5 * num(c_d);
  }
  // Sort by id.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return id[a] < id[b]; });
  DumpFrame frame;
  frame.timestep = h.timestep;
  frame.file = ref.file;
  frame.line = ref.line;
  for (int a = 0; a < 3; ++a) frame.box[a][0] = h.box[a][0], frame.box[a][1] = h.box[a][1];
  frame.id.resize(n);
  frame.type.resize(n);
  frame.position.resize(3 * n);
  frame.velocity.resize(v.size());
  frame.angular_velocity.resize(w.size());
  frame.radius.resize(rad.size());
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t o = order[k];
    if (k > 0 && id[o] == frame.id[k - 1]) {
      throw InputError(fmt::format("{}: atom id {} appears twice in this frame", Where(ref.file, ref.line), id[o]));
    }
    frame.id[k] = id[o];
    frame.type[k] = type[o];
    for (int a = 0; a < 3; ++a) {
      frame.position[3 * k + a] = x[3 * o + a];
      if (has_v) frame.velocity[3 * k + a] = v[3 * o + a];
      if (has_w) frame.angular_velocity[3 * k + a] = w[3 * o + a];
    }
    if (has_r) frame.radius[k] = rad[o];
  }
  return frame;
}

std::vector<DumpFrame> ReadDumpFile(const fs::path& file) {
  std::vector<DumpFrameRef> refs = IndexDumps({file});
  std::stable_sort(refs.begin(), refs.end(),
                   [](const DumpFrameRef& a, const DumpFrameRef& b) { return a.offset < b.offset; });
  std::vector<DumpFrame> frames;
  frames.reserve(refs.size());
  for (const auto& ref : refs) frames.push_back(ReadDumpFrame(ref));
  return frames;
}

bool LiggghtsImportOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (dumps.empty()) return fail("DUMP: expected at least one LIGGGHTS dump file");
  if (output.empty()) return fail("-o: expected an output file RUN.h5");
  if (!(dt >= 0.0) || !std::isfinite(dt)) return fail(fmt::format("--dt: expected a time step >= 0 s, got {:g}", dt));
  return true;
}

namespace {

// tumbler_export.json beside the dumps (or one level up: dumps in a subfolder); an empty object
// and an empty path when there is none.
struct ExportInfo {
  nlohmann::json json = nlohmann::json::object();
  fs::path path;
};

ExportInfo ReadExportInfo(const fs::path& folder) {
  ExportInfo info;
  for (const fs::path& dir : {folder, folder.parent_path()}) {
    if (fs::exists(dir / "tumbler_export.json")) {
      info.path = dir / "tumbler_export.json";
      break;
    }
  }
  if (info.path.empty()) return info;  // no export information: every key is absent
  std::ifstream in(info.path);
  try {
    info.json = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: not valid JSON ({})", info.path.string(), e.what()));
  }
  if (!info.json.is_object())
    throw InputError(fmt::format("{}: expected a JSON object (what `tumbler export liggghts` writes), got {}",
                                 info.path.string(), info.json.type_name()));
  return info;
}

// --dt, else the export information's "dt".
void ChooseTimeStep(const LiggghtsImportOptions& options, const ExportInfo& info, LiggghtsImportSummary* summary) {
  summary->dt = options.dt;
  summary->dt_source = "--dt";
  if (summary->dt != 0.0) return;
  const nlohmann::json& j = info.json;
  if (info.path.empty() || !j.contains("dt") || !j["dt"].is_number() || !(j["dt"].get<double>() > 0.0)) {
    throw InputError(
        fmt::format("--dt: not given, and no tumbler_export.json with \"dt\" beside {} "
                    "(give the LIGGGHTS timestep in s)",
                    options.dumps.front().string()));
  }
  summary->dt = j["dt"].get<double>();
  summary->dt_source = info.path.string();
}

// The scene (--scene, else scene.toml beside the dumps or the export information) as /meta
// source, with the tumbler keys of it (core/tumbler_keys.h) for `tumbler observe`.
void AddScene(const LiggghtsImportOptions& options, const fs::path& folder, const ExportInfo& info, FileMeta* meta,
              LiggghtsImportSummary* summary) {
  fs::path scene = options.scene;
  if (scene.empty()) {
    for (const fs::path& dir : {folder, info.path.empty() ? folder : info.path.parent_path()}) {
      if (fs::exists(dir / "scene.toml")) {
        scene = dir / "scene.toml";
        break;
      }
    }
  }
  if (scene.empty()) {
    summary->warnings.push_back("no scene.toml beside the dumps: /meta source left empty");
    return;
  }
  std::ifstream in(scene, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot read the scene", scene.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  meta->source = ss.str();
  meta->source_name = info.json.contains("scene_name") && info.json["scene_name"].is_string()
                          ? info.json["scene_name"].get<std::string>()
                          : scene.filename().string();
  summary->scene = scene.string();
  try {
    const Scene parsed = ParseScene(meta->source, scene.string());
    if (parsed.tumbler) WriteTumblerKeys(parsed.keys(), meta);
  } catch (const InputError& e) {
    summary->warnings.push_back(std::string("the scene does not parse, no tumbler keys in /meta: ") + e.what());
  }
}

// The exported deck resets the timestep to 0 when the rotation starts and prints the settling
// steps to rotation_start.txt: steps then count from the start of the run and times from the
// start of rotation, as in `tumbler sim` (run.h). Returns the step offset (0 without the file).
std::int64_t ReadRotationStart(const fs::path& folder, const ExportInfo& info, FileMeta* meta,
                               LiggghtsImportSummary* summary) {
  for (const fs::path& dir : {folder, info.path.empty() ? folder : info.path.parent_path()}) {
    std::ifstream rs(dir / "rotation_start.txt");
    std::int64_t step = 0;
    if (rs >> step) {
      summary->rotation_start_step = step;
      break;
    }
  }
  if (summary->rotation_start_step) {
    meta->extra["rotation_start_step"] = *summary->rotation_start_step;
  } else {
    summary->warnings.push_back("no rotation_start.txt beside the dumps: time = LIGGGHTS step * dt");
  }
  return summary->rotation_start_step.value_or(0);
}

// One snapshot per dump frame, the grains only (wall atoms, type 2, left out), the same grains
// in every frame.
void AppendDumpFrames(const std::vector<DumpFrameRef>& refs, std::int64_t step_offset, StoreWriter& writer,
                      LiggghtsImportSummary* summary) {
  std::vector<std::int64_t> ids;  // grain ids of the first frame (wall atoms excluded)
  std::vector<double> pos, vel, omg, dia;
  std::vector<std::int32_t> species;
  for (std::size_t f = 0; f < refs.size(); ++f) {
    const DumpFrame frame = ReadDumpFrame(refs[f]);
    std::vector<std::size_t> keep;
    keep.reserve(frame.size());
    for (std::size_t k = 0; k < frame.size(); ++k) {
      if (frame.type[k] != 2) keep.push_back(k);
    }
    if (f == 0) {
      for (std::size_t k : keep) ids.push_back(frame.id[k]);
      if (ids.empty()) throw InputError(Where(frame.file, frame.line) + ": no grains (only wall atoms or none)");
    } else {
      bool same = keep.size() == ids.size();
      for (std::size_t k = 0; same && k < keep.size(); ++k) same = frame.id[keep[k]] == ids[k];
      if (!same) {
        throw InputError(
            fmt::format("{}: timestep {} holds {} grains with other ids than the first frame's {} "
                        "(the snapshots need a fixed set of particles: dump after the filling)",
                        Where(frame.file, frame.line), frame.timestep, keep.size(), ids.size()));
      }
    }
    const std::size_t n = keep.size();
    pos.resize(3 * n);
    vel.resize(frame.velocity.empty() ? 0 : 3 * n);
    omg.resize(frame.angular_velocity.empty() ? 0 : 3 * n);
    dia.resize(frame.radius.empty() ? 0 : n);
    species.resize(n);
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t k = keep[j];
      for (int a = 0; a < 3; ++a) {
        pos[3 * j + a] = frame.position[3 * k + a];
        if (!vel.empty()) vel[3 * j + a] = frame.velocity[3 * k + a];
        if (!omg.empty()) omg[3 * j + a] = frame.angular_velocity[3 * k + a];
      }
      if (!dia.empty()) dia[j] = 2.0 * frame.radius[k];
      species[j] = SpeciesOfLiggghtsType(frame.type[k]);
    }
    FrameView view;
    view.step = frame.timestep + step_offset;
    view.time = StepTime(frame.timestep, summary->dt);  // as tumbler sim: the product, exact
    view.position = pos;
    view.velocity = vel;
    view.angular_velocity = omg;
    view.species = species;
    view.diameter = dia;
    try {
      writer.AppendFrame(view);
    } catch (const std::invalid_argument& e) {
      throw InputError(fmt::format("{}: timestep {}: {} (every frame must give the same columns)",
                                   Where(frame.file, frame.line), frame.timestep, e.what()));
    }
    if (f == 0) {
      summary->first_step = view.step;
      summary->first_time = view.time;
    }
    summary->last_step = view.step;
    summary->last_time = view.time;
  }
  summary->frames = refs.size();
  summary->particles = ids.size();
}

}  // namespace

LiggghtsImportSummary ImportLiggghts(const LiggghtsImportOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  LiggghtsImportSummary summary;
  for (const auto& d : options.dumps) CheckInputFile(d, "a LIGGGHTS dump file");
  const fs::path folder = fs::absolute(options.dumps.front()).parent_path();
  const ExportInfo info = ReadExportInfo(folder);
  ChooseTimeStep(options, info, &summary);

  FileMeta meta;
  meta.kind = FileKind::kSimulation;
  AddScene(options, folder, info, &meta, &summary);
  if (info.json.contains("effects") && info.json["effects"].is_array()) {
    for (const auto& e : info.json["effects"]) {
      if (e.is_string()) meta.effects.push_back(e.get<std::string>());
    }
  }
  meta.extra["engine"] = "LIGGGHTS";
  meta.extra["dt"] = summary.dt;
  const std::int64_t step_offset = ReadRotationStart(folder, info, &meta, &summary);

  const std::vector<DumpFrameRef> refs = IndexDumps(options.dumps);
  meta.extra["dumps"] = fmt::format("{} ({} frames in {} files)", options.dumps.front().filename().string(),
                                    refs.size(), options.dumps.size());
  StoreWriterOptions wo;
  wo.author = options.author;
  StoreWriter writer(options.output, wo);
  writer.WriteMeta(meta);
  AppendDumpFrames(refs, step_offset, writer, &summary);
  writer.Commit();
  return summary;
}

}  // namespace tumbler::sim
