// The HDF5/H5MD store (see store.h for the layout). HDF5 C API through the RAII helpers in h5.h.
#include "tumbler/core/store.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <set>
#include <stdexcept>
#include <system_error>

#include <fcntl.h>
#include <fmt/format.h>
#include <pwd.h>
#include <unistd.h>

#include "h5.h"
#include "tumbler/core/atomic_file.h"
#include "tumbler/core/build_commit.h"
#include "tumbler/core/error.h"
#include "tumbler/core/markup.h"
#include "tumbler/core/version.h"

namespace tumbler {

namespace fs = std::filesystem;
using h5::Handle;

// ------------------------------------------------------------------------------------------
// Shared layout constants
// ------------------------------------------------------------------------------------------
namespace {

constexpr const char* kParticles = "/particles/all";
constexpr std::array<const char*, 6> kReservedMeta = {"kind",         "source",      "source_name",
                                                      "tool_version", "tool_commit", "effects"};

enum FieldIndex { kPosition = 0, kVelocity, kAngularVelocity, kSpecies, kDiameter, kFieldCount };

struct FieldSpec {
  const char* name;
  int components;  // 3 -> (frames x N x 3); 1 -> (frames x N)
  bool integer;    // int32 species
  const char* unit;
  const char* xdmf_type;  // XDMF AttributeType
  bool series;            // stored per frame (value/step/time) in files this writer creates; else once
};

constexpr std::array<FieldSpec, kFieldCount> kFields = {{
    {"position", 3, false, "m", "", true},
    {"velocity", 3, false, "m s-1", "Vector", true},
    {"angular_velocity", 3, false, "rad s-1", "Vector", true},
    {"species", 1, true, "", "Scalar", false},
    {"diameter", 1, false, "m", "Scalar", false},
}};

constexpr const char* kIdPath = "/particles/all/id";

std::string FieldPath(int f) { return std::string(kParticles) + "/" + kFields[f].name; }

std::size_t SpanSize(const FrameView& v, int f) {
  switch (f) {
    case kPosition:
      return v.position.size();
    case kVelocity:
      return v.velocity.size();
    case kAngularVelocity:
      return v.angular_velocity.size();
    case kSpecies:
      return v.species.size();
    default:
      return v.diameter.size();
  }
}

const void* SpanData(const FrameView& v, int f) {
  switch (f) {
    case kPosition:
      return v.position.data();
    case kVelocity:
      return v.velocity.data();
    case kAngularVelocity:
      return v.angular_velocity.data();
    case kSpecies:
      return v.species.data();
    default:
      return v.diameter.data();
  }
}

hid_t FileType(int f) { return kFields[f].integer ? H5T_STD_I32LE : H5T_IEEE_F64LE; }
hid_t MemType(int f) { return kFields[f].integer ? H5T_NATIVE_INT32 : H5T_NATIVE_DOUBLE; }

// Which fields a file holds, and how (per frame or once). Fixed by the first frame written, or
// read back from a file (files before the time-independent layout hold every field per frame).
struct Layout {
  std::array<bool, kFieldCount> present{};
  std::array<bool, kFieldCount> series{};
  std::size_t n = 0;
};

// Reads a file's layout (position must be a (frames x N x 3) series). `frames` gets the rows of
// position/value. Throws std::runtime_error(what) describing the first inconsistency.
Layout ReadLayout(hid_t f, hsize_t* frames) {
  Layout l;
  const std::string pos = FieldPath(kPosition) + "/value";
  Handle value = h5::OpenDataset(f, pos);
  const std::vector<hsize_t> dims = h5::Dims(value.get());
  if (dims.size() != 3 || dims[2] != 3) throw std::runtime_error(pos + ": expected a (frames x N x 3) dataset");
  *frames = dims[0];
  l.n = dims[1];
  for (int i = 0; i < kFieldCount; ++i) {
    const std::string p = FieldPath(i);
    const int rank = kFields[i].components == 3 ? 2 : 1;  // without the frame dimension
    if (h5::IsDataset(f, p + "/value")) {
      Handle v = h5::OpenDataset(f, p + "/value");
      const std::vector<hsize_t> d = h5::Dims(v.get());
      const bool ok =
          d.size() == static_cast<std::size_t>(rank + 1) && d[0] == dims[0] && d[1] == l.n && (rank == 1 || d[2] == 3);
      if (!ok) throw std::runtime_error(fmt::format("{}/value: expected {} frames of {} particles", p, dims[0], l.n));
      for (const char* s : {"/step", "/time"}) {
        if (!h5::IsDataset(f, p + s))
          throw std::runtime_error(p + ": no " + (s + 1) + std::string(" dataset (H5MD requires it)"));
        Handle sd = h5::OpenDataset(f, p + s);
        const std::vector<hsize_t> sdims = h5::Dims(sd.get());
        if (sdims.size() != 1 || sdims[0] != dims[0])
          throw std::runtime_error(fmt::format("{}{}: expected {} entries", p, s, dims[0]));
      }
      l.present[i] = true;
      l.series[i] = true;
    } else if (i != kPosition && h5::IsDataset(f, p)) {
      Handle v = h5::OpenDataset(f, p);
      const std::vector<hsize_t> d = h5::Dims(v.get());
      const bool ok = d.size() == static_cast<std::size_t>(rank) && d[0] == l.n && (rank == 1 || d[1] == 3);
      if (!ok) throw std::runtime_error(fmt::format("{}: expected {} particles (a time-independent element)", p, l.n));
      l.present[i] = true;
    }
  }
  return l;
}

// Creates a chunked 1-D dataset (0 rows, unlimited) for step/time.
Handle CreateSeries(hid_t loc, const std::string& path, hid_t type) {
  const hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = 256;
  Handle space = h5::Space(H5Screate_simple(1, &dims, &maxdims), "H5Screate_simple");
  Handle dcpl = h5::ChunkedDcpl({chunk}, 0);
  return h5::Dataset(H5Dcreate2(loc, path.c_str(), type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                     "H5Dcreate2(" + path + ")");
}

// Grows dataset `ds` by one along dimension 0 and writes `buf` (one row) there.
void AppendRow(hid_t ds, hid_t mem_type, const void* buf, const std::string& what) {
  std::vector<hsize_t> dims = h5::Dims(ds);
  const hsize_t row = dims[0];
  dims[0] += 1;
  h5::Check(H5Dset_extent(ds, dims.data()), "H5Dset_extent(" + what + ")");
  Handle fspace = h5::Space(H5Dget_space(ds), "H5Dget_space(" + what + ")");
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = row;
  count[0] = 1;
  h5::Check(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
            "H5Sselect_hyperslab(" + what + ")");
  Handle mspace =
      h5::Space(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), "H5Screate_simple");
  h5::Check(H5Dwrite(ds, mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, buf), "H5Dwrite(" + what + ")");
}

void ShrinkRows(hid_t loc, const std::string& path, hsize_t rows) {
  Handle ds = h5::OpenDataset(loc, path);
  std::vector<hsize_t> dims = h5::Dims(ds.get());
  if (dims.empty() || dims[0] <= rows) return;
  dims[0] = rows;
  h5::Check(H5Dset_extent(ds.get(), dims.data()), "H5Dset_extent(" + path + ")");
}

// The boolean type h5py reads as numpy bool: an enum over int8, FALSE = 0, TRUE = 1.
Handle BoolType() {
  Handle t = h5::Type(H5Tenum_create(H5T_NATIVE_INT8), "H5Tenum_create");
  const std::int8_t no = 0, yes = 1;
  h5::Check(H5Tenum_insert(t.get(), "FALSE", &no), "H5Tenum_insert");
  h5::Check(H5Tenum_insert(t.get(), "TRUE", &yes), "H5Tenum_insert");
  return t;
}

// A `unit` attribute: fixed-length ASCII (H5MD units module); none when the unit is "".
void WriteUnit(hid_t obj, const std::string& unit) {
  if (!unit.empty()) h5::WriteFixedStringAttr(obj, "unit", unit);
}

// Writes a whole dataset (table column, array, time-independent element) of file type `ftype`
// from `data` of memory type `mtype`. Chunked + deflate when large.
void WriteWholeDataset(hid_t loc, const std::string& path, const std::vector<hsize_t>& shape, hid_t ftype, hid_t mtype,
                       const void* data, std::size_t n, const std::string& unit, int deflate_level) {
  Handle space = shape.empty() ? h5::Space(H5Screate(H5S_SCALAR), "H5Screate")
                               : h5::Space(H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr),
                                           "H5Screate_simple");
  Handle dcpl;
  if (!shape.empty() && n >= 1024 && deflate_level > 0) {
    // Chunk along the first dimension, ~64 Ki values per chunk.
    std::vector<hsize_t> chunk = shape;
    hsize_t inner = 1;
    for (std::size_t i = 1; i < shape.size(); ++i) inner *= shape[i];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(shape[0], 65536 / std::max<hsize_t>(inner, 1)));
    dcpl = h5::ChunkedDcpl(chunk, deflate_level);
  } else {
    dcpl = h5::Plist(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate(dataset)");
    h5::Check(H5Pset_obj_track_times(dcpl.get(), false), "H5Pset_obj_track_times");
  }
  Handle lcpl = h5::Plist(H5Pcreate(H5P_LINK_CREATE), "H5Pcreate(link)");
  h5::Check(H5Pset_create_intermediate_group(lcpl.get(), 1), "H5Pset_create_intermediate_group");
  Handle ds = h5::Dataset(H5Dcreate2(loc, path.c_str(), ftype, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
                          "H5Dcreate2(" + path + ")");
  if (n > 0) {
    h5::Check(H5Dwrite(ds.get(), mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite(" + path + ")");
  }
  WriteUnit(ds.get(), unit);
}

// A float64 or int64 dataset (table column or Array).
void WriteNumbers(hid_t loc, const std::string& path, const std::vector<hsize_t>& shape, bool integer, const void* data,
                  std::size_t n, const std::string& unit, int deflate_level) {
  WriteWholeDataset(loc, path, shape, integer ? H5T_STD_I64LE : H5T_IEEE_F64LE,
                    integer ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE, data, n, unit, deflate_level);
}

// XDMF 3 text for ParaView's default readers (Xdmf3ReaderS/T): a temporal collection of
// Polyvertex grids, one per frame. A time series is read with the Xdmf3 hyperslab form of a
// heavy-data item, "FILE:PATH|start:stride:count:dimensions" (the nested ItemType="HyperSlab"
// items of XDMF 2 leave Xdmf3 arrays untyped: "Skipping unrecognized array type [None]");
// time-independent elements are read whole. The cells are the id element (particle i has id
// i), which makes one vertex per particle. `h5_name` is relative to the .xdmf file.
std::string XdmfText(const std::string& h5_name, const Layout& l, const std::vector<double>& times) {
  const std::size_t frames = times.size(), n = l.n;
  const std::string file = EscapeMarkup(h5_name);
  auto item = [&](const std::string& dims, const char* number, const std::string& where) {
    return fmt::format("<DataItem Dimensions=\"{}\" NumberType=\"{}\" Format=\"HDF\">{}:{}</DataItem>", dims, number,
                       file, where);
  };
  auto field = [&](int f, std::size_t i) {
    const bool vec = kFields[f].components == 3;
    const char* number = kFields[f].integer ? "Int\" Precision=\"4" : "Float\" Precision=\"8";
    const std::string dims = vec ? fmt::format("{} 3", n) : fmt::format("{}", n);
    if (!l.series[f]) return item(dims, number, FieldPath(f));
    const std::string slab = vec ? fmt::format("{}/value|{} 0 0:1 1 1:1 {} 3:{} {} 3", FieldPath(f), i, n, frames, n)
                                 : fmt::format("{}/value|{} 0:1 1:1 {}:{} {}", FieldPath(f), i, n, frames, n);
    return item(dims, number, slab);
  };
  const std::string ids = item(fmt::format("{}", n), "Int\" Precision=\"8", kIdPath);
  std::string x;
  x += "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n";
  x += "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n <Domain>\n";
  x += "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t i = 0; i < frames; ++i) {
    x += fmt::format("   <Grid Name=\"frame_{}\" GridType=\"Uniform\">\n", i);
    x += fmt::format("    <Time Value=\"{}\"/>\n", ShortestText(times[i]));
    x += fmt::format("    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\">\n", n);
    x += "     " + ids + "\n    </Topology>\n";
    x += "    <Geometry GeometryType=\"XYZ\">\n     " + field(kPosition, i) + "\n    </Geometry>\n";
    for (int f = kVelocity; f < kFieldCount; ++f) {
      if (!l.present[f]) continue;
      x += fmt::format("    <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"Node\">\n     {}\n    </Attribute>\n",
                       kFields[f].name, kFields[f].xdmf_type, field(f, i));
    }
    x += "    <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n     " + ids + "\n    </Attribute>\n";
    x += "   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x;
}

void FsyncPath(const fs::path& p) {
  const int fd = ::open(p.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// The one message of a write that HDF5 could not finish (a full disk, most often), naming the
// target the user asked for (not the hidden temporary).
InputError WriteFailure(const fs::path& target, const std::string& call, const h5::H5Failure& e) {
  const std::string& reason = e.system_reason();
  if (!reason.empty()) return InputError(fmt::format("{}: cannot finish writing ({})", target.string(), reason));
  return InputError(
      fmt::format("{}: cannot finish writing (HDF5 {} failed: {}; disk full?)", target.string(), call, e.what()));
}

}  // namespace

const char* ToString(FileKind kind) { return kind == FileKind::kExperiment ? "experiment" : "simulation"; }

bool FileMeta::IsValid(std::string* why) const {
  for (const auto& [key, value] : extra) {
    (void)value;
    if (key.empty() || std::find(kReservedMeta.begin(), kReservedMeta.end(), key) != kReservedMeta.end()) {
      if (why != nullptr) *why = "meta key '" + key + "' is empty or reserved";
      return false;
    }
  }
  return true;
}

FrameView Frame::view() const {
  FrameView v;
  v.step = step;
  v.time = time;
  v.position = position;
  v.velocity = velocity;
  v.angular_velocity = angular_velocity;
  v.species = species;
  v.diameter = diameter;
  return v;
}

std::size_t NonFiniteParticles(const Frame& frame) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 2 < frame.position.size(); i += 3)
    n += std::isfinite(frame.position[i] + frame.position[i + 1] + frame.position[i + 2]) ? 0 : 1;
  return n;
}

bool StoreWriterOptions::IsValid(std::string* why) const {
  if (deflate_level < 0 || deflate_level > 9) {
    if (why != nullptr) *why = fmt::format("deflate_level: expected 0..9, got {}", deflate_level);
    return false;
  }
  if (chunk_frames < 1) {
    if (why != nullptr) *why = "chunk_frames: expected >= 1, got 0";
    return false;
  }
  return true;
}

std::string DefaultAuthor() {
  if (const char* a = std::getenv("TUMBLER_AUTHOR"); a != nullptr && a[0] != '\0') return a;
  std::vector<char> buf(16384);
  passwd pw{};
  passwd* found = nullptr;
  if (getpwuid_r(geteuid(), &pw, buf.data(), buf.size(), &found) == 0 && found != nullptr &&
      found->pw_name != nullptr && found->pw_name[0] != '\0')
    return found->pw_name;
  for (const char* var : {"USER", "LOGNAME"}) {
    if (const char* u = std::getenv(var); u != nullptr && u[0] != '\0') return u;
  }
  return "unknown";
}

// ------------------------------------------------------------------------------------------
// Writer
// ------------------------------------------------------------------------------------------
struct StoreWriter::Impl {
  fs::path target;
  fs::path temp;
  StoreWriterOptions options;
  std::optional<AtomicFile> atomic;  // non-resumable writers
  Handle file;                       // open during calls (always open when !resumable)
  bool done = false;                 // committed or discarded

  // Snapshot layout, fixed by the first frame (or read back on Resume).
  bool layout = false;
  Layout l;
  std::vector<std::int32_t> fixed_species;  // the time-independent elements, as stored
  std::vector<double> fixed_diameter;
  std::vector<double> times;  // (frames), s
  std::int64_t last_step = -1;

  hid_t Open() {
    if (!file) {
      h5::InitHdf5();
      file = h5::File(H5Fopen(temp.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "H5Fopen(" + temp.string() + ")");
    }
    return file.get();
  }
  void CloseFile() { file.Close("H5Fclose"); }

  // Runs `fn` with the file open; closes it afterwards for resumable writers; converts HDF5
  // failures to InputError naming the file.
  template <class Fn>
  void Call(const char* what, Fn&& fn) {
    if (done) throw std::logic_error(std::string("StoreWriter::") + what + " after Commit/Discard");
    try {
      fn(Open());
      if (options.resumable) CloseFile();
    } catch (const h5::H5Failure& e) {
      if (options.resumable) file.Reset();
      throw WriteFailure(target, what, e);
    } catch (...) {
      if (options.resumable) file.Reset();
      throw;
    }
  }

  // /particles/all/id = 0 .. N-1 (time-independent).
  void WriteIds(hid_t f) const {
    std::vector<std::int64_t> ids(l.n);
    for (std::size_t i = 0; i < l.n; ++i) ids[i] = static_cast<std::int64_t>(i);
    WriteNumbers(f, kIdPath, {static_cast<hsize_t>(l.n)}, true, ids.data(), ids.size(), "", options.deflate_level);
  }

  void CreateLayout(hid_t f, const FrameView& v) {
    l.n = v.position.size() / 3;
    const std::size_t n = l.n;
    for (int i = 0; i < kFieldCount; ++i) {
      l.present[i] = SpanSize(v, i) > 0;
      l.series[i] = kFields[i].series;
    }
    Handle all = h5::CreateGroup(f, kParticles);
    Handle box = h5::CreateGroup(f, std::string(kParticles) + "/box");
    h5::WriteIntAttr(box.get(), "dimension", {3}, /*scalar=*/true);
    h5::WriteFixedStringArrayAttr(box.get(), "boundary", {"none", "none", "none"});
    for (int i = 0; i < kFieldCount; ++i) {
      if (!l.present[i]) continue;
      const std::string g = FieldPath(i);
      const int c = kFields[i].components;
      if (!l.series[i]) {
        std::vector<hsize_t> shape = {n};
        if (c == 3) shape.push_back(3);
        WriteWholeDataset(f, g, shape, FileType(i), MemType(i), SpanData(v, i), SpanSize(v, i), kFields[i].unit,
                          options.deflate_level);
        if (i == kSpecies) fixed_species.assign(v.species.begin(), v.species.end());
        if (i == kDiameter) fixed_diameter.assign(v.diameter.begin(), v.diameter.end());
        continue;
      }
      Handle group = h5::CreateGroup(f, g);
      std::vector<hsize_t> dims = {0, n}, maxdims = {H5S_UNLIMITED, n};
      std::vector<hsize_t> chunk = {options.chunk_frames, std::min<hsize_t>(n, 1u << 18)};
      if (c == 3) {
        dims.push_back(3);
        maxdims.push_back(3);
        chunk.push_back(3);
      }
      Handle space =
          h5::Space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()), "H5Screate_simple");
      Handle dcpl = h5::ChunkedDcpl(chunk, options.deflate_level);
      Handle value = h5::Dataset(
          H5Dcreate2(f, (g + "/value").c_str(), FileType(i), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
          "H5Dcreate2(" + g + "/value)");
      WriteUnit(value.get(), kFields[i].unit);
      CreateSeries(f, g + "/step", H5T_STD_I64LE);
      Handle time = CreateSeries(f, g + "/time", H5T_IEEE_F64LE);
      WriteUnit(time.get(), "s");
    }
    WriteIds(f);
    layout = true;
  }
};

fs::path StoreWriter::PartialPath(const fs::path& target) { return fs::path(target.string() + ".partial"); }

StoreWriter::StoreWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

StoreWriter::StoreWriter(fs::path target, StoreWriterOptions options) : impl_(std::make_unique<Impl>()) {
  h5::InitHdf5();
  std::string why;
  if (!options.IsValid(&why)) throw InputError(target.string() + ": store options: " + why);
  if (options.author.empty()) options.author = DefaultAuthor();
  Impl& m = *impl_;
  m.target = target;
  m.options = options;
  if (options.resumable) {
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      throw InputError(target.string() + ": output folder '" + dir.string() + "' does not exist");
    }
    m.temp = PartialPath(target);
  } else {
    m.atomic.emplace(target);
    m.temp = m.atomic->temp_path();
  }
  try {
    Handle fcpl = h5::Plist(H5Pcreate(H5P_FILE_CREATE), "H5Pcreate(file)");
    H5Pset_obj_track_times(fcpl.get(), false);  // best effort (root group)
    m.file = h5::File(H5Fcreate(m.temp.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), "H5Fcreate");
    const hid_t f = m.file.get();
    Handle h5md = h5::CreateGroup(f, "/h5md");
    h5::WriteIntAttr(h5md.get(), "version", {1, 1}, /*scalar=*/false);
    Handle author = h5::CreateGroup(f, "/h5md/author");
    h5::WriteFixedStringAttr(author.get(), "name", options.author);
    Handle creator = h5::CreateGroup(f, "/h5md/creator");
    h5::WriteFixedStringAttr(creator.get(), "name", "tumbler");
    h5::WriteFixedStringAttr(creator.get(), "version", kVersion);
    Handle units = h5::CreateGroup(f, "/h5md/modules/units");
    h5::WriteIntAttr(units.get(), "version", {1, 0}, /*scalar=*/false);
    h5::WriteFixedStringAttr(units.get(), "system", "SI");
    h5md.Reset();
    author.Reset();
    creator.Reset();
    units.Reset();
    if (options.resumable) m.CloseFile();
  } catch (const h5::H5Failure& e) {
    m.file.Reset();
    std::error_code ec;
    fs::remove(m.temp, ec);
    throw WriteFailure(target, "H5Fcreate", e);
  }
}

StoreWriter StoreWriter::Resume(fs::path target, std::int64_t last_step, StoreWriterOptions options) {
  h5::InitHdf5();
  options.resumable = true;
  std::string why;
  if (!options.IsValid(&why)) throw InputError(target.string() + ": store options: " + why);
  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
  m.target = target;
  m.temp = PartialPath(target);
  m.options = options;
  std::error_code ec;
  if (!fs::is_regular_file(m.temp, ec)) {
    throw InputError(m.temp.string() + ": no partial run file to resume (run without --resume)");
  }
  if (H5Fis_hdf5(m.temp.c_str()) <= 0) {
    throw InputError(m.temp.string() + ": cannot resume: not an HDF5 file");
  }
  try {
    m.file = h5::File(H5Fopen(m.temp.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), "H5Fopen");
  } catch (const h5::H5Failure&) {
    throw InputError(m.temp.string() +
                     ": cannot resume: the partial HDF5 file is damaged (interrupted while writing?); "
                     "run again without --resume");
  }
  try {
    const hid_t f = m.file.get();
    if (!h5::IsGroup(f, "/h5md")) {
      throw InputError(m.temp.string() + ": cannot resume: not a tumbler store (no /h5md group)");
    }
    const std::string pos = FieldPath(kPosition);
    if (h5::IsDataset(f, pos + "/value")) {
      hsize_t frames = 0;
      try {
        m.l = ReadLayout(f, &frames);
      } catch (const h5::H5Failure&) {
        throw;
      } catch (const std::runtime_error& e) {
        throw InputError(m.temp.string() + ": cannot resume: " + e.what());
      }
      m.layout = true;
      // The time-independent elements, to check later frames against.
      if (m.l.present[kSpecies] && !m.l.series[kSpecies]) {
        Handle ds = h5::OpenDataset(f, FieldPath(kSpecies));
        m.fixed_species.resize(m.l.n);
        h5::Check(H5Dread(ds.get(), H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.fixed_species.data()),
                  "H5Dread(species)");
      }
      if (m.l.present[kDiameter] && !m.l.series[kDiameter]) {
        Handle ds = h5::OpenDataset(f, FieldPath(kDiameter));
        m.fixed_diameter.resize(m.l.n);
        h5::Check(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.fixed_diameter.data()),
                  "H5Dread(diameter)");
      }
      // Frames to keep: those with step <= last_step (steps increase).
      Handle step_ds = h5::OpenDataset(f, pos + "/step");
      Handle time_ds = h5::OpenDataset(f, pos + "/time");
      std::vector<std::int64_t> steps(h5::Dims(step_ds.get())[0]);
      std::vector<double> times(h5::Dims(time_ds.get())[0]);
      if (!steps.empty()) {
        h5::Check(H5Dread(step_ds.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, steps.data()),
                  "H5Dread(step)");
      }
      if (!times.empty()) {
        h5::Check(H5Dread(time_ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, times.data()),
                  "H5Dread(time)");
      }
      std::size_t keep = 0;
      while (keep < frames && keep < times.size() && steps[keep] <= last_step) ++keep;
      step_ds.Reset();
      time_ds.Reset();
      for (int i = 0; i < kFieldCount; ++i) {
        if (!m.l.present[i] || !m.l.series[i]) continue;
        for (const char* d : {"/value", "/step", "/time"}) ShrinkRows(f, FieldPath(i) + d, keep);
      }
      // A file from before the id element gets it (the XDMF sidecar's cells are the ids).
      if (!h5::IsDataset(f, kIdPath)) m.WriteIds(f);
      m.times.assign(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(keep));
      m.last_step = keep > 0 ? steps[keep - 1] : -1;
    }
    m.CloseFile();
  } catch (const h5::H5Failure& e) {
    throw InputError(fmt::format("{}: cannot resume ({})", m.temp.string(), e.what()));
  }
  return StoreWriter(std::move(impl));
}

StoreWriter::~StoreWriter() {
  if (!impl_ || impl_->done) return;
  impl_->file.Reset();
  // A non-resumable temporary is removed by ~AtomicFile; a resumable one is kept.
}

StoreWriter::StoreWriter(StoreWriter&&) noexcept = default;
StoreWriter& StoreWriter::operator=(StoreWriter&&) noexcept = default;

void StoreWriter::WriteMeta(const FileMeta& meta) {
  std::string why;
  if (!meta.IsValid(&why)) throw InputError(impl_->target.string() + ": /meta: " + why);
  impl_->Call("WriteMeta", [&](hid_t f) {
    h5::RemoveLink(f, "/meta");
    Handle g = h5::CreateGroup(f, "/meta");
    h5::WriteStringAttr(g.get(), "kind", ToString(meta.kind));
    h5::WriteStringAttr(g.get(), "source", meta.source);
    h5::WriteStringAttr(g.get(), "source_name", meta.source_name);
    h5::WriteStringAttr(g.get(), "tool_version", meta.tool_version.empty() ? kVersion : meta.tool_version);
    h5::WriteStringArrayAttr(g.get(), "effects", meta.effects);
    h5::WriteStringAttr(g.get(), "tool_commit", meta.tool_commit.empty() ? kCommit : meta.tool_commit);
    for (const auto& [key, value] : meta.extra) {
      switch (value.kind()) {
        case MetaValue::Kind::kReal:
          h5::WriteRealAttr(g.get(), key, value.real());
          break;
        case MetaValue::Kind::kInteger:
          h5::WriteInt64Attr(g.get(), key, value.integer());
          break;
        default:
          h5::WriteStringAttr(g.get(), key, value.text());
      }
    }
  });
}

void StoreWriter::AppendFrame(const FrameView& v) {
  Impl& m = *impl_;
  if (v.position.empty() || v.position.size() % 3 != 0) {
    throw std::invalid_argument("StoreWriter::AppendFrame: position must be (N x 3) with N > 0");
  }
  const std::size_t n = v.position.size() / 3;
  if (m.layout) {
    if (n != m.l.n) {
      throw std::invalid_argument(fmt::format("StoreWriter::AppendFrame: {} particles, the file has {}", n, m.l.n));
    }
    for (int i = 0; i < kFieldCount; ++i) {
      if ((SpanSize(v, i) > 0) != m.l.present[i]) {
        throw std::invalid_argument(std::string("StoreWriter::AppendFrame: field ") + kFields[i].name +
                                    (m.l.present[i] ? " missing" : " not in the first frame"));
      }
    }
    if (v.step <= m.last_step) {
      throw std::invalid_argument(fmt::format("StoreWriter::AppendFrame: step {} after step {}", v.step, m.last_step));
    }
  }
  for (int i = 0; i < kFieldCount; ++i) {
    const std::size_t sz = SpanSize(v, i);
    if (sz > 0 && sz != n * static_cast<std::size_t>(kFields[i].components)) {
      throw std::invalid_argument(fmt::format("StoreWriter::AppendFrame: {} has {} values, expected {}",
                                              kFields[i].name, sz, n * kFields[i].components));
    }
  }
  if (m.layout) {
    // The time-independent elements are stored once: a frame must repeat them.
    const bool same_species =
        !m.l.present[kSpecies] || m.l.series[kSpecies] ||
        std::equal(v.species.begin(), v.species.end(), m.fixed_species.begin(), m.fixed_species.end());
    const bool same_diameter =
        !m.l.present[kDiameter] || m.l.series[kDiameter] ||
        (v.diameter.size() == m.fixed_diameter.size() &&
         std::memcmp(v.diameter.data(), m.fixed_diameter.data(), v.diameter.size() * sizeof(double)) == 0);
    if (!same_species || !same_diameter) {
      throw std::invalid_argument(
          fmt::format("StoreWriter::AppendFrame: step {}: {} differ from the first frame's "
                      "(the file stores them once)",
                      v.step, !same_species ? "species" : "diameters"));
    }
  }
  m.Call("AppendFrame", [&](hid_t f) {
    if (!m.layout) m.CreateLayout(f, v);
    for (int i = 0; i < kFieldCount; ++i) {
      if (!m.l.present[i] || !m.l.series[i]) continue;
      const std::string g = FieldPath(i);
      Handle value = h5::OpenDataset(f, g + "/value");
      AppendRow(value.get(), MemType(i), SpanData(v, i), g + "/value");
      Handle step = h5::OpenDataset(f, g + "/step");
      AppendRow(step.get(), H5T_NATIVE_INT64, &v.step, g + "/step");
      Handle time = h5::OpenDataset(f, g + "/time");
      AppendRow(time.get(), H5T_NATIVE_DOUBLE, &v.time, g + "/time");
    }
  });
  m.times.push_back(v.time);
  m.last_step = v.step;
}

std::size_t StoreWriter::frame_count() const { return impl_->times.size(); }
std::size_t StoreWriter::particle_count() const { return impl_->l.n; }
std::int64_t StoreWriter::last_step() const { return impl_->last_step; }

void StoreWriter::WriteTable(const ObservationTable& table) {
  std::string why;
  if (!table.IsValid(&why)) throw InputError(impl_->target.string() + ": /observations: " + why);
  const int deflate = impl_->options.deflate_level;
  impl_->Call("WriteTable", [&](hid_t f) {
    Handle obs = h5::RequireGroup(f, "/observations");
    obs.Reset();
    const std::string path = "/observations/" + table.name;
    h5::RemoveLink(f, path);
    Handle g = h5::CreateGroup(f, path);
    std::vector<std::string> names;
    for (const Column& c : table.columns) {
      names.push_back(c.name);
      const std::vector<hsize_t> shape = {static_cast<hsize_t>(c.size())};
      if (c.type == ColumnType::kBool) {
        std::vector<std::int8_t> b(c.integer.begin(), c.integer.end());
        Handle t = BoolType();
        WriteWholeDataset(g.get(), c.name, shape, t.get(), t.get(), b.data(), b.size(), "", deflate);
      } else {
        const bool integer = c.type == ColumnType::kInt64;
        const void* data =
            integer ? static_cast<const void*>(c.integer.data()) : static_cast<const void*>(c.real.data());
        WriteNumbers(g.get(), c.name, shape, integer, data, c.size(), c.unit, deflate);
      }
      if (!c.nan_meaning.empty()) {
        Handle ds = h5::OpenDataset(g.get(), c.name);
        h5::WriteStringAttr(ds.get(), "nan_meaning", c.nan_meaning);
      }
    }
    h5::WriteStringArrayAttr(g.get(), "columns", names);
    for (const auto& [key, value] : table.attributes) h5::WriteStringAttr(g.get(), key, value);
  });
}

void StoreWriter::WriteArray(const std::string& path, const Array& array) {
  if (path.size() < 2 || path[0] != '/' || path.back() == '/') {
    throw std::invalid_argument("StoreWriter::WriteArray: expected an absolute dataset path, got '" + path + "'");
  }
  for (const char* reserved : {"/h5md", "/meta", "/particles"}) {
    const std::string r = reserved;
    if (path == r || path.rfind(r + "/", 0) == 0) {
      throw std::invalid_argument("StoreWriter::WriteArray: '" + path + "' is under " + r);
    }
  }
  std::string why;
  if (!array.IsValid(&why)) throw InputError(impl_->target.string() + ": " + path + ": " + why);
  const int deflate = impl_->options.deflate_level;
  impl_->Call("WriteArray", [&](hid_t f) {
    h5::RemoveLink(f, path);
    std::vector<hsize_t> shape(array.shape.begin(), array.shape.end());
    const bool integer = array.type == ColumnType::kInt64;
    const void* data =
        integer ? static_cast<const void*>(array.integer.data()) : static_cast<const void*>(array.real.data());
    WriteNumbers(f, path, shape, integer, data, array.size(), array.unit, deflate);
  });
}

void StoreWriter::Remove(const std::string& path) {
  for (const char* reserved : {"/", "/h5md", "/meta", "/particles"}) {
    if (path == reserved) throw std::invalid_argument("StoreWriter::Remove: refusing to remove " + path);
  }
  impl_->Call("Remove", [&](hid_t f) { h5::RemoveLink(f, path); });
}

void StoreWriter::Flush() {
  Impl& m = *impl_;
  if (m.done) throw std::logic_error("StoreWriter::Flush after Commit/Discard");
  if (m.file) {
    try {
      h5::Check(H5Fflush(m.file.get(), H5F_SCOPE_GLOBAL), "H5Fflush");
    } catch (const h5::H5Failure& e) {
      throw WriteFailure(m.target, "H5Fflush", e);
    }
  }
  FsyncPath(m.temp);
}

void StoreWriter::Commit() {
  Impl& m = *impl_;
  if (m.done) throw std::logic_error("StoreWriter::Commit twice (or after Discard)");
  try {
    m.file.Close("H5Fclose");  // the final flush: where a full disk shows
  } catch (const h5::H5Failure& e) {
    throw WriteFailure(m.target, "H5Fclose", e);
  }
  FsyncPath(m.temp);
  std::optional<AtomicFile> xdmf;
  if (m.options.write_xdmf && m.layout && !m.times.empty()) {
    fs::path xdmf_target = m.target;
    xdmf_target.replace_extension(".xdmf");
    xdmf.emplace(xdmf_target);
    xdmf->Write(XdmfText(m.target.filename().string(), m.l, m.times));
  }
  if (m.atomic) {
    m.atomic->Commit();
  } else {
    std::error_code ec;
    fs::rename(m.temp, m.target, ec);
    if (ec) throw InputError(m.target.string() + ": cannot write (" + ec.message() + ")");
  }
  if (xdmf) xdmf->Commit();
  m.done = true;
}

void StoreWriter::Discard() {
  Impl& m = *impl_;
  if (m.done) return;
  m.file.Reset();
  m.atomic.reset();  // removes a non-resumable temporary
  std::error_code ec;
  fs::remove(m.temp, ec);
  m.done = true;
}

const fs::path& StoreWriter::target() const { return impl_->target; }
const fs::path& StoreWriter::temp_path() const { return impl_->temp; }

// ------------------------------------------------------------------------------------------
// Reader
// ------------------------------------------------------------------------------------------
struct StoreReader::Impl {
  fs::path path;
  Handle file;
  FileMeta meta;
  bool snapshots = false;
  Layout l;
  std::size_t frames = 0;
  std::vector<std::int32_t> fixed_species;  // time-independent elements (read at open)
  std::vector<double> fixed_diameter;

  [[noreturn]] void Fail(const std::string& where, const std::string& what) const {
    throw InputError(path.string() + ": " + where + ": " + what);
  }
};

namespace {
template <class T>
std::vector<T> ReadAll(hid_t f, const std::string& path, hid_t mem_type) {
  Handle ds = h5::OpenDataset(f, path);
  Handle space = h5::Space(H5Dget_space(ds.get()), "H5Dget_space(" + path + ")");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) throw h5::H5Failure("H5Sget_simple_extent_npoints(" + path + ")");
  std::vector<T> v(static_cast<std::size_t>(n));
  if (n > 0) h5::Check(H5Dread(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "H5Dread(" + path + ")");
  return v;
}
}  // namespace

StoreReader::StoreReader(const fs::path& path) : impl_(std::make_unique<Impl>()) {
  h5::InitHdf5();
  Impl& m = *impl_;
  m.path = path;
  const std::string name = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(name + ": no such file (expected a tumbler HDF5 file)");
  if (!fs::is_regular_file(path, ec)) throw InputError(name + ": not a regular file (expected a tumbler HDF5 file)");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    throw InputError(name + ": not an HDF5 file (expected a tumbler HDF5 file: H5MD 1.1 with /meta)");
  }
  const hid_t fid = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (fid < 0) {
    throw InputError(name + ": truncated or damaged HDF5 file (HDF5 cannot open it; was it written completely?)");
  }
  m.file = Handle(fid, H5Fclose);
  try {
    const hid_t f = m.file.get();
    if (!h5::IsGroup(f, "/h5md") || !h5::HasAttr(h5::OpenGroup(f, "/h5md").get(), "version")) {
      throw InputError(name +
                       ": not a tumbler file: HDF5 without an /h5md group with a version "
                       "attribute (expected H5MD 1.1 with /meta, written by tumbler)");
    }
    {
      Handle h5md = h5::OpenGroup(f, "/h5md");
      const std::vector<std::int64_t> version = h5::ReadIntArrayAttr(h5md.get(), "version");
      if (version.size() != 2 || version[0] != 1) {
        throw InputError(name + ": /h5md version: expected H5MD 1.x, got an unsupported version");
      }
    }
    if (!h5::IsGroup(f, "/meta")) {
      throw InputError(name + ": not a tumbler file: no /meta group (an H5MD file from another program?)");
    }
    Handle meta = h5::OpenGroup(f, "/meta");
    if (!h5::HasAttr(meta.get(), "kind")) {
      throw InputError(name + ": /meta: no attribute 'kind' (expected experiment or simulation)");
    }
    const std::string kind = h5::ReadStringAttr(meta.get(), "kind");
    if (kind == "experiment") {
      m.meta.kind = FileKind::kExperiment;
    } else if (kind == "simulation") {
      m.meta.kind = FileKind::kSimulation;
    } else {
      throw InputError(name + ": /meta kind: expected experiment or simulation, got '" + kind + "'");
    }
    for (const std::string& key : h5::ListAttrs(meta.get())) {
      if (key == "kind") continue;
      if (key == "effects") {
        m.meta.effects = h5::ReadStringArrayAttr(meta.get(), key);
        continue;
      }
      // Numbers are typed attributes; files written before that hold them as text.
      const H5T_class_t cls = h5::AttrClass(meta.get(), key);
      const bool single = h5::AttrSize(meta.get(), key) == 1;
      MetaValue value;
      if (cls == H5T_STRING && single)
        value = h5::ReadStringAttr(meta.get(), key);
      else if (cls == H5T_FLOAT && single)
        value = h5::ReadRealAttr(meta.get(), key);
      else if (cls == H5T_INTEGER && single)
        value = h5::ReadInt64Attr(meta.get(), key);
      else
        continue;  // another kind of attribute someone added: not ours to interpret
      if (key == "source")
        m.meta.source = value.ToText();
      else if (key == "source_name")
        m.meta.source_name = value.ToText();
      else if (key == "tool_version")
        m.meta.tool_version = value.ToText();
      else if (key == "tool_commit")
        m.meta.tool_commit = value.ToText();
      else
        m.meta.extra[key] = value;
    }
    const std::string pos = FieldPath(kPosition);
    if (h5::IsDataset(f, pos + "/value")) {
      hsize_t frames = 0;
      try {
        m.l = ReadLayout(f, &frames);
      } catch (const h5::H5Failure&) {
        throw;
      } catch (const std::runtime_error& e) {
        throw InputError(name + ": " + e.what());
      }
      m.snapshots = true;
      m.frames = frames;
      if (m.l.present[kSpecies] && !m.l.series[kSpecies])
        m.fixed_species = ReadAll<std::int32_t>(f, FieldPath(kSpecies), H5T_NATIVE_INT32);
      if (m.l.present[kDiameter] && !m.l.series[kDiameter])
        m.fixed_diameter = ReadAll<double>(f, FieldPath(kDiameter), H5T_NATIVE_DOUBLE);
    }
  } catch (const h5::H5Failure& e) {
    throw InputError(name + ": unreadable HDF5 structure (" + std::string(e.what()) + ")");
  }
}

StoreReader::~StoreReader() = default;
StoreReader::StoreReader(StoreReader&&) noexcept = default;
StoreReader& StoreReader::operator=(StoreReader&&) noexcept = default;

const fs::path& StoreReader::path() const { return impl_->path; }
const FileMeta& StoreReader::meta() const { return impl_->meta; }
bool StoreReader::has_snapshots() const { return impl_->snapshots; }
std::size_t StoreReader::frame_count() const { return impl_->frames; }
std::size_t StoreReader::particle_count() const { return impl_->l.n; }

std::vector<std::int64_t> StoreReader::steps() const {
  if (!impl_->snapshots) return {};
  try {
    return ReadAll<std::int64_t>(impl_->file.get(), FieldPath(kPosition) + "/step", H5T_NATIVE_INT64);
  } catch (const h5::H5Failure& e) {
    impl_->Fail(FieldPath(kPosition) + "/step", e.what());
  }
}

std::vector<double> StoreReader::times() const {
  if (!impl_->snapshots) return {};
  try {
    return ReadAll<double>(impl_->file.get(), FieldPath(kPosition) + "/time", H5T_NATIVE_DOUBLE);
  } catch (const h5::H5Failure& e) {
    impl_->Fail(FieldPath(kPosition) + "/time", e.what());
  }
}

Frame StoreReader::ReadFrame(std::size_t i) const {
  const Impl& m = *impl_;
  if (i >= m.frames)
    m.Fail("frame " + std::to_string(i), fmt::format("out of range (the file has {} frames)", m.frames));
  Frame frame;
  const hid_t f = m.file.get();
  const std::string pos = FieldPath(kPosition);
  try {
    auto read_one = [&](const std::string& path, hid_t mem_type, void* buf) {
      Handle ds = h5::OpenDataset(f, path);
      std::vector<hsize_t> dims = h5::Dims(ds.get());
      std::vector<hsize_t> start(dims.size(), 0), count = dims;
      start[0] = i;
      count[0] = 1;
      Handle fspace = h5::Space(H5Dget_space(ds.get()), "H5Dget_space");
      h5::Check(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
                "H5Sselect_hyperslab(" + path + ")");
      Handle mspace =
          h5::Space(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), "H5Screate_simple");
      h5::Check(H5Dread(ds.get(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, buf), "H5Dread(" + path + ")");
    };
    read_one(pos + "/step", H5T_NATIVE_INT64, &frame.step);
    read_one(pos + "/time", H5T_NATIVE_DOUBLE, &frame.time);
    std::array<std::vector<double>*, kFieldCount> real = {&frame.position, &frame.velocity, &frame.angular_velocity,
                                                          nullptr, &frame.diameter};
    for (int k = 0; k < kFieldCount; ++k) {
      if (!m.l.present[k]) continue;
      if (!m.l.series[k]) {  // time-independent: the same for every frame
        if (k == kSpecies) frame.species = m.fixed_species;
        if (k == kDiameter) frame.diameter = m.fixed_diameter;
        continue;
      }
      const std::size_t count = m.l.n * static_cast<std::size_t>(kFields[k].components);
      if (kFields[k].integer) {
        frame.species.resize(count);
        read_one(FieldPath(k) + "/value", H5T_NATIVE_INT32, frame.species.data());
      } else {
        real[k]->resize(count);
        read_one(FieldPath(k) + "/value", H5T_NATIVE_DOUBLE, real[k]->data());
      }
    }
  } catch (const h5::H5Failure& e) {
    m.Fail("frame " + std::to_string(i), std::string("cannot read (") + e.what() + ")");
  }
  return frame;
}

std::vector<std::string> StoreReader::table_names() const {
  const hid_t f = impl_->file.get();
  std::vector<std::string> names;
  try {
    if (!h5::IsGroup(f, "/observations")) return names;
    Handle obs = h5::OpenGroup(f, "/observations");
    for (const std::string& child : h5::ListChildren(obs.get())) {
      if (!h5::IsGroup(obs.get(), child)) continue;
      Handle g = h5::OpenGroup(obs.get(), child);
      if (h5::HasAttr(g.get(), "columns")) names.push_back(child);
    }
  } catch (const h5::H5Failure& e) {
    impl_->Fail("/observations", e.what());
  }
  return names;
}

bool StoreReader::has_table(const std::string& name) const {
  const std::vector<std::string> names = table_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

ObservationTable StoreReader::ReadTable(const std::string& name) const {
  const Impl& m = *impl_;
  const hid_t f = m.file.get();
  const std::string path = "/observations/" + name;
  ObservationTable table;
  table.name = name;
  try {
    if (!h5::IsGroup(f, path))
      m.Fail(path, "no such table (tables: " + fmt::format("{}", fmt::join(table_names(), ", ")) + ")");
    Handle g = h5::OpenGroup(f, path);
    if (!h5::HasAttr(g.get(), "columns")) m.Fail(path, "no 'columns' attribute (not an observation table)");
    const std::vector<std::string> columns = h5::ReadStringArrayAttr(g.get(), "columns");
    for (const std::string& c : columns) {
      if (!h5::IsDataset(g.get(), c)) m.Fail(path, "column '" + c + "' listed in 'columns' is missing");
      Handle ds = h5::OpenDataset(g.get(), c);
      const std::vector<hsize_t> dims = h5::Dims(ds.get());
      if (dims.size() != 1) m.Fail(path + "/" + c, "expected a 1-D column");
      const H5T_class_t cls = h5::TypeClass(ds.get());
      std::string unit, nan_meaning;
      if (h5::HasAttr(ds.get(), "unit")) unit = UpdatedUnit(h5::ReadStringAttr(ds.get(), "unit"));
      if (h5::HasAttr(ds.get(), "nan_meaning")) nan_meaning = h5::ReadStringAttr(ds.get(), "nan_meaning");
      ds.Reset();
      if (cls == H5T_INTEGER) {
        table.AddInteger(c, unit, ReadAll<std::int64_t>(g.get(), c, H5T_NATIVE_INT64));
      } else if (cls == H5T_FLOAT) {
        table.AddReal(c, unit, ReadAll<double>(g.get(), c, H5T_NATIVE_DOUBLE)).nan_meaning = nan_meaning;
      } else if (cls == H5T_ENUM) {
        Handle t = BoolType();  // reading converts by member name: FALSE / TRUE only
        const std::vector<std::int8_t> b = ReadAll<std::int8_t>(g.get(), c, t.get());
        table.AddBool(c, std::vector<std::int64_t>(b.begin(), b.end()));
      } else {
        m.Fail(path + "/" + c, "expected a float64, int64 or boolean column");
      }
    }
    for (const std::string& key : h5::ListAttrs(g.get())) {
      if (key == "columns") continue;
      try {
        table.attributes[key] = h5::ReadStringAttr(g.get(), key);
      } catch (const h5::H5Failure&) {
        // non-string attribute: ignore
      }
    }
  } catch (const h5::H5Failure& e) {
    m.Fail(path, std::string("cannot read (") + e.what() + ")");
  }
  std::string why;
  if (!table.HasValidShape(&why)) m.Fail(path, why);
  return table;
}

bool StoreReader::has_array(const std::string& path) const { return h5::IsDataset(impl_->file.get(), path); }

std::vector<std::size_t> StoreReader::ArrayShape(const std::string& path) const {
  const Impl& m = *impl_;
  std::vector<std::size_t> shape;
  try {
    if (!h5::IsDataset(m.file.get(), path)) m.Fail(path, "no such dataset");
    Handle ds = h5::OpenDataset(m.file.get(), path);
    for (hsize_t d : h5::Dims(ds.get())) shape.push_back(static_cast<std::size_t>(d));
  } catch (const h5::H5Failure& e) {
    m.Fail(path, std::string("cannot read (") + e.what() + ")");
  }
  return shape;
}

Array StoreReader::ReadArray(const std::string& path) const {
  const Impl& m = *impl_;
  const hid_t f = m.file.get();
  Array a;
  try {
    if (!h5::IsDataset(f, path)) m.Fail(path, "no such dataset");
    Handle ds = h5::OpenDataset(f, path);
    for (hsize_t d : h5::Dims(ds.get())) a.shape.push_back(static_cast<std::size_t>(d));
    const H5T_class_t cls = h5::TypeClass(ds.get());
    if (h5::HasAttr(ds.get(), "unit")) a.unit = UpdatedUnit(h5::ReadStringAttr(ds.get(), "unit"));
    ds.Reset();
    if (cls == H5T_INTEGER) {
      a.type = ColumnType::kInt64;
      a.integer = ReadAll<std::int64_t>(f, path, H5T_NATIVE_INT64);
    } else if (cls == H5T_FLOAT) {
      a.real = ReadAll<double>(f, path, H5T_NATIVE_DOUBLE);
    } else {
      m.Fail(path, "expected a numeric dataset");
    }
  } catch (const h5::H5Failure& e) {
    m.Fail(path, std::string("cannot read (") + e.what() + ")");
  }
  return a;
}

}  // namespace tumbler
