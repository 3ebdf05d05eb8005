// Placeholder translation unit so the tumbler::calibration target exists before its first source lands.
// Remove once calibration/src holds real sources.
namespace tumbler::calibration {
const char* LibraryName() { return "calibration"; }
}  // namespace tumbler::calibration
