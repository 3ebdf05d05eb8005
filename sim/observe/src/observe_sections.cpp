// Simulated gelatin sections, wrapping section_cut.h: the bed of the LAST
// frame (the gelatin is poured after tumbling) cut by yz planes at the requested x offsets;
// table "section_band" in the one schema of core/section_band.h (MakeSectionCutTable).
#include <fmt/format.h>

#include "observe_internal.h"
#include "tumbler/sim/observer.h"
#include "tumbler/sim/section_cut.h"

namespace tumbler::sim {
namespace {

class SectionsObserver final : public Observer {
 public:
  SectionsObserver(const ObserverContext& ctx, std::vector<double> planes) : ctx_(ctx), planes_(std::move(planes)) {}
  std::string name() const override { return "sections"; }
  // Cut at the end of the run (the gelatin photographs the bed after tumbling): only the last
  // frame matters; one per rotation is kept meanwhile.
  Sampling sampling() const override { return {ctx_.period(), 0.0}; }
  void Observe(const ObservedFrame& f) override { last_.Set(f); }

  Observations Finish() override {
    Observations out;
    std::vector<SectionCut> cuts;
    std::vector<std::string> msgs;
    if (last_.valid()) {
      for (double x : planes_) {
        SectionCutOptions o;
        o.plane_x = x;
        o.tumbler = ctx_.tumbler;
        o.diameter = ctx_.particle_diameter;
        cuts.push_back(CutSection(last_.view(), o));
        msgs.push_back(cuts.back().BriefReport());
      }
    }
    ObservationTable t = MakeSectionCutTable(cuts);
    t.attributes["time"] = fmt::format("{:.17g}", last_.time);
    out.tables.push_back(std::move(t));
    out.notes.push_back(fmt::format("sections at t = {:.3g} s: {}", last_.time, fmt::join(msgs, "; ")));
    return out;
  }

 private:
  ObserverContext ctx_;
  std::vector<double> planes_;
  observe_detail::FrameCopy last_;
};

}  // namespace

std::unique_ptr<Observer> MakeSectionsObserver(const ObserverContext& ctx, const std::vector<double>& planes_x) {
  return std::make_unique<SectionsObserver>(ctx, planes_x);
}

}  // namespace tumbler::sim
