#pragma once
// Text inside XML or HTML: & < > " ' written as entities. The one escaper of the XDMF sidecar
// (core/store.h), the comparison report (report/report.h) and the material fit's report.
#include <string>
#include <string_view>

namespace tumbler {

std::string EscapeMarkup(std::string_view text);

}  // namespace tumbler
