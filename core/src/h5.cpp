#include "h5.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>

namespace tumbler::h5 {

void InitHdf5() {
  static const bool done = [] {
    H5dont_atexit();  // before the library initialises itself (any other call)
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)done;
  // Cheap; also covers a library re-initialised after H5close().
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

namespace {

// H5Ewalk2 callback: the first "errno = N" in a description of the stack.
herr_t FindErrno(unsigned /*n*/, const H5E_error2_t* e, void* out) {
  int* errnum = static_cast<int*>(out);
  if (*errnum != 0 || e == nullptr || e->desc == nullptr) return 0;
  const char* p = std::strstr(e->desc, "errno = ");
  if (p != nullptr) *errnum = std::atoi(p + 8);
  return 0;
}

}  // namespace

std::string SystemReasonOfLastFailure() {
  int errnum = 0;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, FindErrno, &errnum);
  return errnum > 0 ? std::strerror(errnum) : "";
}

void Handle::Close(const char* what) {
  if (id_ < 0) return;
  const herr_t s = closer_ != nullptr ? closer_(id_) : 0;
  id_ = H5I_INVALID_HID;
  Check(s, what);
}

Handle Wrap(hid_t id, Handle::Closer closer, const std::string& what) {
  if (id < 0) throw H5Failure(what, SystemReasonOfLastFailure());
  return Handle(id, closer);
}

void Check(herr_t status, const std::string& what) {
  if (status < 0) throw H5Failure(what, SystemReasonOfLastFailure());
}

namespace {

std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : path) {
    if (c == '/') {
      if (!cur.empty()) parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) parts.push_back(cur);
  return parts;
}

H5O_type_t ObjectType(hid_t loc, const std::string& path) {
  if (!Exists(loc, path)) return H5O_TYPE_UNKNOWN;
  H5O_info_t info;
  if (H5Oget_info_by_name(loc, path.c_str(), &info, H5P_DEFAULT) < 0) return H5O_TYPE_UNKNOWN;
  return info.type;
}

Handle NoTimesGcpl() {
  Handle gcpl = Plist(H5Pcreate(H5P_GROUP_CREATE), "H5Pcreate(group)");
  Check(H5Pset_obj_track_times(gcpl.get(), false), "H5Pset_obj_track_times");
  return gcpl;
}

Handle Utf8VarString() {
  Handle t = Type(H5Tcopy(H5T_C_S1), "H5Tcopy");
  Check(H5Tset_size(t.get(), H5T_VARIABLE), "H5Tset_size");
  Check(H5Tset_cset(t.get(), H5T_CSET_UTF8), "H5Tset_cset");
  return t;
}

void WriteAttrRaw(hid_t obj, const std::string& name, hid_t type, hid_t space, const void* buf) {
  DeleteAttr(obj, name);
  Handle a = Attr(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "H5Acreate2(" + name + ")");
  Check(H5Awrite(a.get(), type, buf), "H5Awrite(" + name + ")");
}

// Reads all strings of a string attribute (fixed or variable length).
std::vector<std::string> ReadStrings(hid_t obj, const std::string& name, bool* scalar) {
  Handle a = Attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "H5Aopen(" + name + ")");
  Handle ftype = Type(H5Aget_type(a.get()), "H5Aget_type(" + name + ")");
  if (H5Tget_class(ftype.get()) != H5T_STRING) throw H5Failure("attribute " + name + " is not a string");
  Handle space = Space(H5Aget_space(a.get()), "H5Aget_space(" + name + ")");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw H5Failure("H5Sget_simple_extent_ndims(" + name + ")");
  *scalar = rank == 0;
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) throw H5Failure("H5Sget_simple_extent_npoints(" + name + ")");
  std::vector<std::string> out;
  if (n == 0) return out;
  if (H5Tis_variable_str(ftype.get()) > 0) {
    Handle mtype = Utf8VarString();
    std::vector<char*> buf(static_cast<std::size_t>(n), nullptr);
    Check(H5Aread(a.get(), mtype.get(), buf.data()), "H5Aread(" + name + ")");
    for (char* s : buf) out.emplace_back(s != nullptr ? s : "");
    H5Dvlen_reclaim(mtype.get(), space.get(), H5P_DEFAULT, buf.data());
  } else {
    // Read the bytes as stored (a C string type of the same width would be NUL-terminated and
    // lose the last character of a NUL-padded string).
    const std::size_t width = H5Tget_size(ftype.get());
    Handle mtype = Type(H5Tcopy(ftype.get()), "H5Tcopy");
    std::vector<char> buf(width * static_cast<std::size_t>(n), '\0');
    Check(H5Aread(a.get(), mtype.get(), buf.data()), "H5Aread(" + name + ")");
    for (hssize_t i = 0; i < n; ++i) {
      const char* p = buf.data() + static_cast<std::size_t>(i) * width;
      out.emplace_back(p, strnlen(p, width));
    }
  }
  return out;
}

}  // namespace

bool Exists(hid_t loc, const std::string& path) {
  if (path.empty() || path == "/") return true;
  const bool absolute = path[0] == '/';
  std::string prefix;
  for (const std::string& part : SplitPath(path)) {
    prefix = prefix.empty() ? (absolute ? "/" + part : part) : prefix + "/" + part;
    if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    // A link may dangle; the object must resolve too.
    if (H5Oexists_by_name(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

bool IsGroup(hid_t loc, const std::string& path) { return path == "/" || ObjectType(loc, path) == H5O_TYPE_GROUP; }
bool IsDataset(hid_t loc, const std::string& path) { return ObjectType(loc, path) == H5O_TYPE_DATASET; }

Handle OpenGroup(hid_t loc, const std::string& path) {
  return Group(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), "H5Gopen2(" + path + ")");
}
Handle OpenDataset(hid_t loc, const std::string& path) {
  return Dataset(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), "H5Dopen2(" + path + ")");
}

Handle CreateGroup(hid_t loc, const std::string& path) {
  Handle lcpl = Plist(H5Pcreate(H5P_LINK_CREATE), "H5Pcreate(link)");
  Check(H5Pset_create_intermediate_group(lcpl.get(), 1), "H5Pset_create_intermediate_group");
  Handle gcpl = NoTimesGcpl();
  return Group(H5Gcreate2(loc, path.c_str(), lcpl.get(), gcpl.get(), H5P_DEFAULT), "H5Gcreate2(" + path + ")");
}

Handle RequireGroup(hid_t loc, const std::string& path) {
  return IsGroup(loc, path) ? OpenGroup(loc, path) : CreateGroup(loc, path);
}

void RemoveLink(hid_t loc, const std::string& path) {
  if (!Exists(loc, path)) return;
  Check(H5Ldelete(loc, path.c_str(), H5P_DEFAULT), "H5Ldelete(" + path + ")");
}

std::vector<std::string> ListChildren(hid_t group) {
  H5G_info_t info;
  Check(H5Gget_info(group, &info), "H5Gget_info");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) throw H5Failure("H5Lget_name_by_idx");
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    H5Lget_name_by_idx(group, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(len));
    names.push_back(name);
  }
  return names;
}

bool HasAttr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

void DeleteAttr(hid_t obj, const std::string& name) {
  if (HasAttr(obj, name)) Check(H5Adelete(obj, name.c_str()), "H5Adelete(" + name + ")");
}

void WriteStringAttr(hid_t obj, const std::string& name, const std::string& value) {
  Handle t = Utf8VarString();
  Handle space = Space(H5Screate(H5S_SCALAR), "H5Screate");
  const char* p = value.c_str();
  WriteAttrRaw(obj, name, t.get(), space.get(), &p);
}

void WriteStringArrayAttr(hid_t obj, const std::string& name, const std::vector<std::string>& v) {
  Handle t = Utf8VarString();
  const hsize_t n = v.size();
  Handle space = Space(H5Screate_simple(1, &n, nullptr), "H5Screate_simple");
  std::vector<const char*> ptrs;
  for (const std::string& s : v) ptrs.push_back(s.c_str());
  const char* dummy = "";
  WriteAttrRaw(obj, name, t.get(), space.get(), ptrs.empty() ? &dummy : ptrs.data());
}

void WriteFixedStringArrayAttr(hid_t obj, const std::string& name, const std::vector<std::string>& v) {
  std::size_t width = 1;
  for (const std::string& s : v) width = std::max(width, s.size());
  Handle t = Type(H5Tcopy(H5T_C_S1), "H5Tcopy");
  Check(H5Tset_size(t.get(), width), "H5Tset_size");
  Check(H5Tset_strpad(t.get(), H5T_STR_NULLPAD), "H5Tset_strpad");
  std::vector<char> buf(width * std::max<std::size_t>(v.size(), 1), '\0');
  for (std::size_t i = 0; i < v.size(); ++i) std::memcpy(buf.data() + i * width, v[i].data(), v[i].size());
  const hsize_t n = v.size();
  Handle space = Space(H5Screate_simple(1, &n, nullptr), "H5Screate_simple");
  WriteAttrRaw(obj, name, t.get(), space.get(), buf.data());
}

void WriteIntAttr(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v, bool scalar) {
  const hsize_t n = v.size();
  Handle space =
      scalar ? Space(H5Screate(H5S_SCALAR), "H5Screate") : Space(H5Screate_simple(1, &n, nullptr), "H5Screate_simple");
  WriteAttrRaw(obj, name, H5T_STD_I32LE, space.get(), v.data());
}

void WriteFixedStringAttr(hid_t obj, const std::string& name, const std::string& value) {
  bool ascii = true;
  for (unsigned char c : value) ascii = ascii && c < 0x80;
  Handle t = Type(H5Tcopy(H5T_C_S1), "H5Tcopy");
  Check(H5Tset_size(t.get(), std::max<std::size_t>(1, value.size())), "H5Tset_size");
  Check(H5Tset_strpad(t.get(), H5T_STR_NULLPAD), "H5Tset_strpad");
  Check(H5Tset_cset(t.get(), ascii ? H5T_CSET_ASCII : H5T_CSET_UTF8), "H5Tset_cset");
  std::string buf = value.empty() ? std::string(1, '\0') : value;
  Handle space = Space(H5Screate(H5S_SCALAR), "H5Screate");
  WriteAttrRaw(obj, name, t.get(), space.get(), buf.data());
}

void WriteRealAttr(hid_t obj, const std::string& name, double value) {
  DeleteAttr(obj, name);
  Handle space = Space(H5Screate(H5S_SCALAR), "H5Screate");
  Handle a = Attr(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                  "H5Acreate2(" + name + ")");
  Check(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value), "H5Awrite(" + name + ")");
}

void WriteInt64Attr(hid_t obj, const std::string& name, std::int64_t value) {
  DeleteAttr(obj, name);
  Handle space = Space(H5Screate(H5S_SCALAR), "H5Screate");
  Handle a = Attr(H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                  "H5Acreate2(" + name + ")");
  Check(H5Awrite(a.get(), H5T_NATIVE_INT64, &value), "H5Awrite(" + name + ")");
}

H5T_class_t AttrClass(hid_t obj, const std::string& name) {
  Handle a = Attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "H5Aopen(" + name + ")");
  Handle t = Type(H5Aget_type(a.get()), "H5Aget_type(" + name + ")");
  return H5Tget_class(t.get());
}

hssize_t AttrSize(hid_t obj, const std::string& name) {
  Handle a = Attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "H5Aopen(" + name + ")");
  Handle space = Space(H5Aget_space(a.get()), "H5Aget_space(" + name + ")");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) throw H5Failure("H5Sget_simple_extent_npoints(" + name + ")");
  return n;
}

namespace {
template <class T>
T ReadScalarAttr(hid_t obj, const std::string& name, hid_t mem_type) {
  if (AttrSize(obj, name) != 1) throw H5Failure("attribute " + name + " is not a single value");
  Handle a = Attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "H5Aopen(" + name + ")");
  T v{};
  Check(H5Aread(a.get(), mem_type, &v), "H5Aread(" + name + ")");
  return v;
}
}  // namespace

double ReadRealAttr(hid_t obj, const std::string& name) { return ReadScalarAttr<double>(obj, name, H5T_NATIVE_DOUBLE); }

std::int64_t ReadInt64Attr(hid_t obj, const std::string& name) {
  return ReadScalarAttr<std::int64_t>(obj, name, H5T_NATIVE_INT64);
}

std::string ReadStringAttr(hid_t obj, const std::string& name) {
  bool scalar = false;
  const std::vector<std::string> v = ReadStrings(obj, name, &scalar);
  if (v.size() != 1) throw H5Failure("attribute " + name + " is not a single string");
  return v[0];
}

std::vector<std::string> ReadStringArrayAttr(hid_t obj, const std::string& name) {
  bool scalar = false;
  return ReadStrings(obj, name, &scalar);
}

std::vector<std::int64_t> ReadIntArrayAttr(hid_t obj, const std::string& name) {
  Handle a = Attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "H5Aopen(" + name + ")");
  Handle ftype = Type(H5Aget_type(a.get()), "H5Aget_type(" + name + ")");
  if (H5Tget_class(ftype.get()) != H5T_INTEGER) throw H5Failure("attribute " + name + " is not an integer");
  Handle space = Space(H5Aget_space(a.get()), "H5Aget_space(" + name + ")");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) throw H5Failure("H5Sget_simple_extent_npoints(" + name + ")");
  std::vector<std::int64_t> v(static_cast<std::size_t>(n));
  if (n > 0) Check(H5Aread(a.get(), H5T_NATIVE_INT64, v.data()), "H5Aread(" + name + ")");
  return v;
}

std::vector<std::string> ListAttrs(hid_t obj) {
  H5O_info_t info;
  Check(H5Oget_info(obj, &info), "H5Oget_info");
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    const ssize_t len = H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) throw H5Failure("H5Aget_name_by_idx");
    std::string name(static_cast<std::size_t>(len) + 1, '\0');
    H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(), H5P_DEFAULT);
    name.resize(static_cast<std::size_t>(len));
    names.push_back(name);
  }
  return names;
}

std::vector<hsize_t> Dims(hid_t dataset) {
  Handle space = Space(H5Dget_space(dataset), "H5Dget_space");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) throw H5Failure("H5Sget_simple_extent_ndims");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

H5T_class_t TypeClass(hid_t dataset) {
  Handle t = Type(H5Dget_type(dataset), "H5Dget_type");
  return H5Tget_class(t.get());
}

Handle ChunkedDcpl(const std::vector<hsize_t>& chunk, int deflate_level) {
  Handle dcpl = Plist(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate(dataset)");
  Check(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk");
  if (deflate_level > 0) {
    Check(H5Pset_shuffle(dcpl.get()), "H5Pset_shuffle");
    Check(H5Pset_deflate(dcpl.get(), static_cast<unsigned>(deflate_level)), "H5Pset_deflate");
  }
  Check(H5Pset_obj_track_times(dcpl.get(), false), "H5Pset_obj_track_times");
  return dcpl;
}

}  // namespace tumbler::h5
