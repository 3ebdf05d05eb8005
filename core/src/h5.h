#pragma once
// Internal: RAII handles and small helpers over the HDF5 C API (1.10). Not a public header.
// Every hid_t lives in a Handle and is closed on every path, errors included. Every failing
// call throws H5Failure (a std::runtime_error saying which call failed and, when the failure
// came from the operating system, why: "H5Dwrite(/x): No space left on device"); the store
// turns it into InputError naming the file. InitHdf5 switches off HDF5's own error-stack
// printing (users see one line from us, not HDF5's traceback) and its exit-time clean-up.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <hdf5.h>

namespace tumbler::h5 {

class H5Failure : public std::runtime_error {
 public:
  explicit H5Failure(const std::string& what, std::string system_reason = "")
      : std::runtime_error(system_reason.empty() ? what : what + ": " + system_reason),
        system_reason_(std::move(system_reason)) {}
  // strerror of the errno HDF5's file driver reported (e.g. "No space left on device"), or "".
  const std::string& system_reason() const { return system_reason_; }

 private:
  std::string system_reason_;
};

// Call before any other HDF5 function (every store entry point does; idempotent):
//  - turns off HDF5's automatic error printing for the default error stack;
//  - turns off HDF5's atexit clean-up (H5dont_atexit). HDF5 1.10 keeps the id of a file whose
//    H5Fclose failed (a full disk: the final flush fails) after freeing the file, and its
//    exit-time clean-up then closes it again and crashes. Every handle here is closed by its
//    Handle, so the clean-up has nothing else to do.
void InitHdf5();

// The errno the file driver put on HDF5's current error stack, as strerror text ("" if none).
// Only meaningful right after the failing call (each API call clears the stack).
std::string SystemReasonOfLastFailure();

// One hid_t with its close function; move-only. Invalid ids (< 0) are never closed.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { Reset(); }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      Reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      closer_ = o.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }
  void Reset() {
    if (id_ >= 0 && closer_ != nullptr) closer_(id_);
    id_ = H5I_INVALID_HID;
  }
  // Closes now and reports failure (H5Fclose of a file, where it matters). The handle is
  // invalid afterwards either way (a failed close is not retried).
  void Close(const char* what);

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Throws H5Failure(what) when id < 0; else wraps it.
Handle Wrap(hid_t id, Handle::Closer closer, const std::string& what);
inline Handle File(hid_t id, const std::string& what) { return Wrap(id, H5Fclose, what); }
inline Handle Group(hid_t id, const std::string& what) { return Wrap(id, H5Gclose, what); }
inline Handle Dataset(hid_t id, const std::string& what) { return Wrap(id, H5Dclose, what); }
inline Handle Space(hid_t id, const std::string& what) { return Wrap(id, H5Sclose, what); }
inline Handle Type(hid_t id, const std::string& what) { return Wrap(id, H5Tclose, what); }
inline Handle Attr(hid_t id, const std::string& what) { return Wrap(id, H5Aclose, what); }
inline Handle Plist(hid_t id, const std::string& what) { return Wrap(id, H5Pclose, what); }

// Throws H5Failure(what) when status < 0.
void Check(herr_t status, const std::string& what);

// --- links and groups -------------------------------------------------------------------
// True if every component of the absolute or relative `path` exists below `loc`.
bool Exists(hid_t loc, const std::string& path);
bool IsGroup(hid_t loc, const std::string& path);    // exists and is a group
bool IsDataset(hid_t loc, const std::string& path);  // exists and is a dataset
Handle OpenGroup(hid_t loc, const std::string& path);
Handle OpenDataset(hid_t loc, const std::string& path);
// Creates the group (and missing parents); object times not tracked (reproducible bytes).
Handle CreateGroup(hid_t loc, const std::string& path);
// Opens the group if it exists, else creates it (with parents).
Handle RequireGroup(hid_t loc, const std::string& path);
void RemoveLink(hid_t loc, const std::string& path);  // no-op if absent
// Names of the links directly below a group, in name order.
std::vector<std::string> ListChildren(hid_t group);

// --- attributes -------------------------------------------------------------------------
bool HasAttr(hid_t obj, const std::string& name);
void DeleteAttr(hid_t obj, const std::string& name);  // no-op if absent
// Variable-length UTF-8 string (scalar) / string array (rank 1; empty -> 0 elements).
void WriteStringAttr(hid_t obj, const std::string& name, const std::string& value);
void WriteStringArrayAttr(hid_t obj, const std::string& name, const std::vector<std::string>& v);
// Fixed-length (NUL-padded, width = longest) string array: H5MD's `boundary`.
void WriteFixedStringArrayAttr(hid_t obj, const std::string& name, const std::vector<std::string>& v);
void WriteIntAttr(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v, bool scalar);
// Fixed-length (NUL-padded, width = its length) scalar string, character set ASCII when every
// byte is, else UTF-8: H5MD's author/creator strings and units.
void WriteFixedStringAttr(hid_t obj, const std::string& name, const std::string& value);
// Scalar float64 / int64.
void WriteRealAttr(hid_t obj, const std::string& name, double value);
void WriteInt64Attr(hid_t obj, const std::string& name, std::int64_t value);
// The attribute's datatype class (H5T_STRING, H5T_FLOAT, H5T_INTEGER, ...) and number of
// elements (1 for a scalar).
H5T_class_t AttrClass(hid_t obj, const std::string& name);
hssize_t AttrSize(hid_t obj, const std::string& name);
// A scalar (or single-element) float / integer attribute, converted to double / int64.
double ReadRealAttr(hid_t obj, const std::string& name);
std::int64_t ReadInt64Attr(hid_t obj, const std::string& name);
// Read strings of either fixed or variable length; scalar or rank-1. Throw H5Failure if the
// attribute is not a string.
std::string ReadStringAttr(hid_t obj, const std::string& name);
std::vector<std::string> ReadStringArrayAttr(hid_t obj, const std::string& name);
std::vector<std::int64_t> ReadIntArrayAttr(hid_t obj, const std::string& name);
// Names of all attributes of an object.
std::vector<std::string> ListAttrs(hid_t obj);

// --- datasets ---------------------------------------------------------------------------
std::vector<hsize_t> Dims(hid_t dataset);
H5T_class_t TypeClass(hid_t dataset);

// Creation property list: chunked (chunk dims given; all > 0), deflate (0 = off), no times.
Handle ChunkedDcpl(const std::vector<hsize_t>& chunk, int deflate_level);

}  // namespace tumbler::h5
