# cmake -DINPUT=figures.py -DOUTPUT=figures_script.cpp -P embed_script.cmake
# Writes a C++ source defining tumbler::report::EmbeddedFigureScript() with INPUT's text, so the
# `tumbler` binary draws its figures wherever it is installed. The text is split into raw string
# pieces (compilers limit one literal's length).
file(READ "${INPUT}" text)
string(LENGTH "${text}" n)
set(pieces "")
set(pos 0)
while(pos LESS n)
  string(SUBSTRING "${text}" ${pos} 8000 piece)
  string(APPEND pieces "    R\"tumblerpy(${piece})tumblerpy\",\n")
  math(EXPR pos "${pos} + 8000")
endwhile()
file(WRITE "${OUTPUT}.tmp"
"// Generated from report/figures.py by report/cmake/embed_script.cmake. Do not edit.\n"
"#include <string>\n\n#include \"tumbler/report/report.h\"\n\n"
"namespace tumbler::report {\n\nconst std::string& EmbeddedFigureScript() {\n"
"  static const char* const kPieces[] = {\n${pieces}  };\n"
"  static const std::string kText = [] {\n    std::string s;\n"
"    for (const char* p : kPieces) s += p;\n    return s;\n  }();\n  return kText;\n}\n\n"
"}  // namespace tumbler::report\n")
file(RENAME "${OUTPUT}.tmp" "${OUTPUT}")
