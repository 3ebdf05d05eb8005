#include "tumbler/sim/run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "tumbler/core/cleanup.h"
#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/step_time.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/sim/checkpoint.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/observer.h"
#include "tumbler/sim/state_guard.h"
#include "tumbler/sim/step.h"

namespace tumbler::sim {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string Hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--:--";
  const long t = std::lround(s);
  return fmt::format("{:02d}:{:02d}:{:02d}", t / 3600, (t / 60) % 60, t % 60);
}

// Feeds the inline observers the current state (particle-id order, like a snapshot).
void FeedObservers(std::vector<std::unique_ptr<Observer>>& obs, const std::vector<std::size_t>& due, const Model& m,
                   const State& s, double time) {
  const std::vector<double> x = GatherById(s, s.x), v = GatherById(s, s.v);
  std::vector<double> diam(m.radius.size());
  for (std::size_t i = 0; i < diam.size(); ++i) diam[i] = 2.0 * m.radius[i];
  ObservedFrame of;
  of.time = time;
  of.step = s.step;
  of.frame.step = s.step;
  of.frame.time = time;
  of.frame.position = x;
  of.frame.velocity = v;
  of.frame.species = m.species;
  of.frame.diameter = diam;
  for (std::size_t j : due) obs[j]->Observe(of);
}

// Appends the current state as one snapshot (particle-id order).
void AppendSnapshot(StoreWriter& w, const Model& m, const State& s, double time) {
  const std::vector<double> x = GatherById(s, s.x), v = GatherById(s, s.v), om = GatherById(s, s.omega);
  std::vector<double> diam(m.radius.size());
  for (std::size_t i = 0; i < diam.size(); ++i) diam[i] = 2.0 * m.radius[i];
  FrameView f;
  f.step = s.step;
  f.time = time;
  f.position = x;
  f.velocity = v;
  f.angular_velocity = om;
  f.species = m.species;
  f.diameter = diam;
  w.AppendFrame(f);
}

}  // namespace

const char* ToString(RunPhase phase) { return phase == RunPhase::kSettle ? "settle" : "rotate"; }

std::string Progress::Line() const {
  const double pct = end_time > 0 ? 100.0 * std::min(1.0, time / end_time) : 100.0;
  const std::string what = explicit_scene                             ? std::string("run")
                           : phase == RunPhase::kSettle && settle > 1 ? fmt::format("settle {}", settle)
                                                                      : std::string(ToString(phase));
  return fmt::format("sim: {} {:3.0f}% t={:.3f}/{:.3f} s  {:.3g} p-steps/s  ETA {}", what, pct, time, end_time,
                     particle_steps_per_second, Hms(eta_seconds));
}

bool RunOptions::IsValid(std::string* why) const {
  if (output.empty()) {
    if (why) *why = "-o: an output file is required";
    return false;
  }
  if (threads < 1) {
    if (why) *why = fmt::format("--threads: expected an integer >= 1, got {}", threads);
    return false;
  }
  if (!(progress_interval > 0)) {
    if (why) *why = "progress_interval: expected > 0 s";
    return false;
  }
  return true;
}

std::string RunSummary::BriefReport() const {
  std::string s = fmt::format("{} {} particles, {} steps, {:.1f} s wall, {:.3g} particle-steps/s, warnings: {}",
                              completed ? "done:" : "stopped:", particles, steps, wall_seconds,
                              particle_steps_per_second, warnings.Describe());
  if (settled)
    s += fmt::format("; settled level {:.4g} m (predicted {:.4g} m, difference {:+.2f} mm; achieved fill {:.3f})",
                     settled_level, predicted_level, 1e3 * (settled_level - predicted_level), achieved_fill);
  return s;
}

namespace {

// One run of a scene: the plain data of the run and its stages, in the order RunScene calls
// them (start or resume, effects and warnings, observers, rotation loop, observations, commit).
class SceneRun {
 public:
  SceneRun(const Scene& given, const RunOptions& opt) : given_(given), opt_(opt), scene_(given) {
    if (opt.seed) scene_.seed = *opt.seed;
  }

  RunSummary Run(State* final_state);

 private:
  void ChooseThreads();
  void CountSteps();
  void CheckState(const State& st);
  void ResumeFromCheckpoint();
  void StartFresh();
  void SettleBed();
  void NoteEffectsAndWarnings();
  void MakeObserverSet();
  FileMeta Meta() const;
  void ObserveDue(std::int64_t r_now, double t_rel);
  bool RotateToEnd(State* final_state);  // false: stopped after the asked-for checkpoints
  void WriteObservations();
  void Commit(State* final_state);

  const Scene& given_;
  const RunOptions& opt_;
  Scene scene_;  // the given scene, with --seed applied
  const Clock::time_point t_start_ = Clock::now();
  RunSummary sum_;
  int threads_ = 1;
  BuiltScene built_;
  double dt_ = 0;
  // Steps of the rotation phase, between snapshots and between checkpoints (0: none).
  std::int64_t total_rot_ = 1, snap_every_ = 1, ckpt_every_ = 0;
  std::filesystem::path ckpt_path_;
  StoreWriterOptions wopt_;
  State state_;
  RunBookkeeping book_;
  std::optional<StoreWriter> writer_;
  ScopedTemporary partial_until_checkpoint_;
  bool have_ckpt_ = false;
  Progress prog_;
  std::optional<StateGuard> guard_;
  // Observers (observer.h): only what [observe] asks for.
  std::vector<std::unique_ptr<Observer>> observers_;
  std::vector<std::string> observer_names_;
  std::vector<std::int64_t> obs_every_;  // steps between inline samples, per observer
  // Frames each observer saw, and how many of those are not among the stored snapshots (an
  // inline observer samples at its own interval): /meta observer.<name>.* say so, and
  // `tumbler observe` knows then why it cannot reproduce the table from the file.
  std::vector<std::int64_t> obs_frames_, obs_unstored_;
  bool observe_inline_ = false;
  std::int64_t r_begin_ = 0;  // the rotation step this process started at
};

// More threads than cores only makes every step wait (and a huge count would start that many
// threads): capped at the cores, with a warning. The bits do not depend on the count.
void SceneRun::ChooseThreads() {
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  threads_ = std::min(opt_.threads, cores);
  if (threads_ < opt_.threads)
    sum_.warning_messages.push_back(
        fmt::format("--threads {}: more than the {} cores of this machine; ran on {}", opt_.threads, cores, threads_));
}

// Step counts from the scene's times: the loader refused runs of more than 1e10 steps, and an
// interval longer than the run is the run (so no conversion overflows).
void SceneRun::CountSteps() {
  total_rot_ = std::max<std::int64_t>(1, std::llround(scene_.run_time() / dt_));
  auto steps_of = [&](double interval) {
    return std::max<std::int64_t>(1, std::llround(std::min(interval / dt_, static_cast<double>(total_rot_))));
  };
  snap_every_ = scene_.output.snapshot_interval ? steps_of(*scene_.output.snapshot_interval) : total_rot_;
  ckpt_every_ = scene_.output.checkpoint_interval ? steps_of(*scene_.output.checkpoint_interval) : 0;
}

// The state stays finite and integrable, or the run stops (state_guard.h), keeping the last
// good checkpoint: checked after every StepN call, before any snapshot or checkpoint.
void SceneRun::CheckState(const State& st) {
  std::error_code ec;
  const std::string outcome = ckpt_every_ > 0 && std::filesystem::exists(ckpt_path_, ec)
                                  ? "; its last good checkpoint " + ckpt_path_.string() + " is kept"
                                  : "; " + opt_.output.string() + " was not written";
  guard_->Check(st, scene_.source_name, outcome);
}

void SceneRun::ResumeFromCheckpoint() {
  // A refilled bed (fill.h SettleToFill) has its own bead count: rebuild the model it fits.
  const int moving = CheckpointMovingParticles(ckpt_path_);
  if (scene_.tumbler && moving != built_.n_bed && moving >= built_.n_tracers)
    built_ = BuildScene(scene_, threads_, static_cast<std::size_t>(moving - built_.n_tracers));
  ReadCheckpoint(ckpt_path_, scene_.source_text, built_.model, &state_, &book_);
  CheckState(state_);
  Model& model = built_.model;
  book_.threads = threads_;  // any count resumes bitwise (the engine's sums ignore it)
  for (int i = 0; i < model.n; ++i) model.species[i] = book_.species[i];
  model.omega = built_.rotation_omega;
  writer_.emplace(StoreWriter::Resume(opt_.output, state_.step, wopt_));
  sum_.resumed = true;
}

void SceneRun::StartFresh() {
  std::error_code ec;
  std::filesystem::remove(ckpt_path_, ec);  // a stale checkpoint of an earlier run
  book_.settled_level = std::nan("");
  book_.predicted_level = std::nan("");
  book_.achieved_fill = std::nan("");
  book_.bead_tops_level = std::nan("");
  book_.bed_packing = std::nan("");
  if (!scene_.tumbler) {
    state_ = MakeState(built_.model, built_.x0, built_.v0, built_.w0);
    CheckState(state_);
  } else {
    SettleBed();
  }
  book_.rotation_start_step = state_.step;
  book_.rotation_start_time = state_.time;
  writer_.emplace(opt_.output, wopt_);
  // Until the first checkpoint, RUN.h5.partial is nothing --resume could use: a signal removes it.
  if (ckpt_every_ > 0) partial_until_checkpoint_ = ScopedTemporary(writer_->temp_path());
}

// Fills and settles the tumbler (fill.h SettleToFill), with progress per settle; the band is
// marked on the settled bed and the tumbler starts turning.
void SceneRun::SettleBed() {
  const auto t_settle = Clock::now();
  auto t_this = t_settle;  // start of the current settle
  int current = 0;
  double last = 0.0, t_first = 0.0;  // t_first: the settle's simulated time at t_this
  FilledBed bed = SettleToFill(scene_, threads_, [&](const State& settling, double t, double t_max, int settle) {
    CheckState(settling);
    const int beads = settling.n_moving;
    if (settle != current) {
      current = settle;
      t_this = Clock::now();
      t_first = t;
    }
    if (!opt_.progress || Since(t_settle) - last < opt_.progress_interval || t <= t_first) return;
    last = Since(t_settle);
    const double el = Since(t_this);
    prog_.phase = RunPhase::kSettle;
    prog_.settle = settle;
    prog_.time = t;
    prog_.end_time = t_max;
    prog_.step = std::llround(t / dt_);
    prog_.particle_steps_per_second = beads * ((t - t_first) / dt_) / std::max(1e-9, el);
    prog_.eta_seconds = (t_max - t) / (t - t_first) * el;  // upper bound (the cap)
    opt_.progress(prog_);
  });
  built_ = std::move(bed.built);
  state_ = std::move(bed.state);
  const SettleSummary& ss = bed.settle;
  book_.achieved_fill = bed.fill.achieved_fill;
  book_.bead_tops_level = bed.fill.tops;
  book_.bed_packing = bed.fill.packing;
  book_.initial_beads = static_cast<std::int64_t>(bed.fill.initial_beads);
  book_.fill_settles = bed.fill.settles;
  book_.settle_steps = ss.steps;
  book_.settle_time = ss.time;
  book_.settle_converged = ss.converged;
  book_.settle_kinetic = ss.kinetic_per_particle;
  book_.settle_threshold = ss.threshold;
  book_.settled_level = ss.level;
  book_.predicted_level = ss.predicted_level;
  if (scene_.bed.has_band())
    book_.band_count = AssignBand(built_.model, state_, *scene_.bed.band_z1, *scene_.bed.band_z2);
  built_.model.omega = built_.rotation_omega;
}

// What the run switched on (sum.effects, /meta effects) and what the user must be told about
// the fill.
void SceneRun::NoteEffectsAndWarnings() {
  sum_.particles = built_.n_bed;
  sum_.wall_particles = built_.n_wall_particles;
  sum_.tracer_id = built_.tracer_id;
  sum_.effects = built_.effects;
  if (scene_.output.snapshot_interval) sum_.effects.push_back("snapshots");
  if (scene_.output.checkpoint_interval) sum_.effects.push_back("checkpoints");
  if (scene_.tumbler && scene_.fill.match_level) sum_.effects.push_back("fill: match_level");
  for (const std::string& e : ActiveEffects(built_.model)) sum_.effects.push_back("engine: " + e);
  if (scene_.tumbler && std::isfinite(book_.achieved_fill) &&
      std::abs(book_.achieved_fill - scene_.tumbler->fill) > 0.01)
    sum_.warning_messages.push_back(
        fmt::format("fill: the settled free surface stands at {:.4g} m against the {:.4g} m that fill = {:g} predicts, "
                    "an achieved fill of {:.3f} ({} beads, bulk packing {:.3f}){}",
                    book_.settled_level, book_.predicted_level, scene_.tumbler->fill, book_.achieved_fill, built_.n_bed,
                    book_.bed_packing,
                    scene_.fill.match_level ? fmt::format(" after {} settles", book_.fill_settles)
                                            : "; [fill] match_level = true refills to the predicted level"));
}

// Without checkpoints the observers sample the run inline at their own interval. With
// checkpoints (a run that may be resumed) they are computed at the end from the stored
// snapshots -- the same frames whether or not the run was interrupted, so a resumed run's
// observations are bitwise those of an uninterrupted one.
void SceneRun::MakeObserverSet() {
  std::vector<std::string> unavailable;
  if (scene_.tumbler && scene_.observe.any()) {
    const ObserverContext ctx = ObserverContext::FromKeys(scene_.keys(), dt_, built_.tracer_ids);
    observers_ = MakeObservers(ObserverRequest::FromScene(scene_.observe, ctx), ctx, &unavailable);
    obs_frames_.assign(observers_.size(), 0);
    obs_unstored_.assign(observers_.size(), 0);
    for (const auto& o : observers_) {
      observer_names_.push_back(o->name());
      sum_.effects.push_back("observer: " + o->name());
      const Sampling sm = o->sampling();
      const double want = ckpt_every_ > 0 ? snap_every_ * dt_ : sm.interval;  // checkpointed: the snapshots
      obs_every_.push_back(std::max<std::int64_t>(1, std::llround(want / dt_)));
    }
    if (!unavailable.empty())
      sum_.warning_messages.push_back(
          fmt::format("[observe] {}: not computed (their measurement modules are not in this build yet); the snapshots "
                      "are stored for `tumbler observe`",
                      fmt::join(unavailable, ", ")));
  }
  observe_inline_ = !observers_.empty() && ckpt_every_ == 0;
  if (scene_.tumbler && scene_.bed.has_band() && book_.band_count == 0)
    sum_.warning_messages.push_back(fmt::format(
        "[particles] band = [{:g}, {:g}] m: no bead of the settled bed lies in it, the run has no band (the tumbler "
        "spans z in [{:g}, {:g}] m)",
        *scene_.bed.band_z1, *scene_.bed.band_z2, -Tumbler(scene_.tumbler->geometry).half_width(),
        Tumbler(scene_.tumbler->geometry).half_width()));
  if (!book_.settle_converged && scene_.tumbler)
    sum_.warning_messages.push_back(
        fmt::format("settling stopped at the cap [fill] settle_max_time = {:g} s with kinetic energy {:.3g} J per "
                    "particle (threshold {:.3g} J)",
                    scene_.fill.settle_max_time, book_.settle_kinetic, book_.settle_threshold));
}

// /meta (written at the start, rewritten at the end with the final counters).
FileMeta SceneRun::Meta() const {
  FileMeta m;
  m.kind = FileKind::kSimulation;
  m.source = scene_.source_text;
  m.source_name = scene_.source_name;
  m.effects = sum_.effects;
  m.extra["contact"] = scene_.contact.Describe();
  m.extra["contact_source"] = ToString(scene_.contact.source);
  m.extra["contact_warnings"] = fmt::format("{}", fmt::join(scene_.contact.warnings, " | "));
  m.extra["dt"] = dt_;
  m.extra["seed"] = scene_.seed;
  m.extra["seed_source"] =
      opt_.seed ? fmt::format("command line (--seed; the scene says {})", given_.seed) : std::string("scene");
  m.extra["particles"] = built_.n_bed;
  m.extra["wall_particles"] = built_.n_wall_particles;
  m.extra["rotation_start_step"] = book_.rotation_start_step;
  m.extra["warnings"] = state_.warnings.Describe();
  m.extra["run_notes"] = fmt::format("{}", fmt::join(sum_.warning_messages, " | "));
  if (scene_.tumbler) {
    m.extra["settled_level"] = book_.settled_level;
    m.extra["predicted_level"] = book_.predicted_level;
    m.extra["bead_tops_level"] = book_.bead_tops_level;
    m.extra["requested_fill"] = scene_.tumbler->fill;
    m.extra["achieved_fill"] = book_.achieved_fill;
    m.extra["bed_packing"] = book_.bed_packing;
    m.extra["fill_beads_initial"] = book_.initial_beads;
    m.extra["fill_settles"] = book_.fill_settles;
    m.extra["settle_steps"] = book_.settle_steps;
    m.extra["settle_time"] = StepTime(book_.settle_steps, dt_);  // s, settle_steps x dt
    m.extra["band_particles"] = book_.band_count;
    m.extra["tracer_id"] = built_.tracer_id;
    m.extra["tracer_ids"] = fmt::format("{}", fmt::join(built_.tracer_ids, ","));
    WriteTumblerKeys(scene_.keys(), &m);
  }
  m.extra["observers"] = fmt::format("{}", fmt::join(observer_names_, ","));
  for (std::size_t j = 0; j < observer_names_.size(); ++j) {
    const std::string key = "observer." + observer_names_[j];
    m.extra[key + ".from"] = observe_inline_ ? "inline" : "snapshots";
    m.extra[key + ".frames"] = obs_frames_[j];
    m.extra[key + ".frames_not_stored"] = obs_unstored_[j];
  }
  return m;
}

// Feeds the inline observers whose interval ends at rotation step r_now.
void SceneRun::ObserveDue(std::int64_t r_now, double t_rel) {
  if (!observe_inline_) return;
  std::vector<std::size_t> due;
  for (std::size_t j = 0; j < observers_.size(); ++j)
    if (r_now % obs_every_[j] == 0 || r_now == total_rot_) due.push_back(j);
  if (due.empty()) return;
  const bool stored = r_now % snap_every_ == 0 || r_now == total_rot_;  // a snapshot is written here too
  for (std::size_t j : due) {
    obs_frames_[j] += 1;
    if (!stored) obs_unstored_[j] += 1;
  }
  const auto t_obs = Clock::now();
  FeedObservers(observers_, due, built_.model, state_, t_rel);
  sum_.timing.observe += Since(t_obs);
}

// The rotation phase (or the explicit run): steps in chunks that end at every snapshot,
// checkpoint and inline observation, with progress on the way.
bool SceneRun::RotateToEnd(State* final_state) {
  RunTiming& tm = sum_.timing;
  Model& model = built_.model;
  const auto t_rot = Clock::now();
  r_begin_ = state_.step - book_.rotation_start_step;
  std::int64_t r = r_begin_;
  double last_progress = 0.0;
  prog_.phase = RunPhase::kRotate;
  prog_.end_time = total_rot_ * dt_;
  const std::int64_t K = snap_every_, C = ckpt_every_;
  while (r < total_rot_) {
    std::int64_t next = std::min<std::int64_t>({total_rot_, (r / K + 1) * K, r + 200});
    if (C > 0) next = std::min(next, (r / C + 1) * C);
    if (observe_inline_)
      for (std::int64_t e : obs_every_) next = std::min(next, (r / e + 1) * e);
    StepN(model, state_, next - r);
    CheckState(state_);
    r = next;
    // Times are rotation steps x dt (core/step_time.h), the same for inline observers and
    // snapshots, so a stored time reads back as the literal (300000 x 1e-05 s == 3.0).
    const double t_rel = StepTime(r, dt_);
    ObserveDue(r, t_rel);
    auto t_out = Clock::now();
    if (r % K == 0 || r == total_rot_) AppendSnapshot(*writer_, model, state_, t_rel);
    if (C > 0 && r % C == 0 && r < total_rot_) {
      writer_->Flush();
      book_.snapshots = static_cast<std::int64_t>(writer_->frame_count());
      book_.checkpoints += 1;
      book_.species = model.species;
      partial_until_checkpoint_.Release();  // first: a checkpoint must never be left without its partial
      WriteCheckpoint(ckpt_path_, scene_.source_text, state_, book_);
      if (opt_.stop_after_checkpoints >= 0 && book_.checkpoints >= opt_.stop_after_checkpoints) {
        tm.output += Since(t_out);
        sum_.completed = false;
        sum_.steps = state_.step;
        sum_.checkpoints = book_.checkpoints;
        sum_.warnings = state_.warnings;
        sum_.wall_seconds = Since(t_start_);
        if (final_state) *final_state = state_;
        return false;  // the writer keeps RUN.h5.partial (resumable), like after a kill -9
      }
    }
    tm.output += Since(t_out);
    const double el = Since(t_rot);
    if (opt_.progress && el - last_progress >= opt_.progress_interval) {
      last_progress = el;
      prog_.time = r * dt_;
      prog_.step = state_.step;
      prog_.particle_steps_per_second = static_cast<double>(state_.n_moving) * (r - r_begin_) / std::max(1e-9, el);
      prog_.eta_seconds = el / std::max<std::int64_t>(1, r - r_begin_) * (total_rot_ - r);
      opt_.progress(prog_);
    }
  }
  sum_.rotation_wall_seconds = Since(t_rot);
  sum_.rotation_steps = total_rot_;
  sum_.simulated_time = total_rot_ * dt_;
  return true;
}

// Finishes the inline observers, or computes them from the stored snapshots, and writes their
// tables and arrays.
void SceneRun::WriteObservations() {
  if (observers_.empty()) return;
  const auto t_obs = Clock::now();
  std::vector<Observations> outs;
  if (observe_inline_) {
    for (auto& o : observers_) outs.push_back(o->Finish());
  } else {
    writer_->Flush();
    const StoreReader reader(writer_->temp_path());
    ObserveRunSummary os = ObserveStore(reader, observers_);
    outs = std::move(os.outputs);
    for (std::size_t j = 0; j < os.frames_used.size() && j < obs_frames_.size(); ++j)
      obs_frames_[j] = os.frames_used[j];
    for (const std::string& w : os.warnings) sum_.warning_messages.push_back(w);
  }
  sum_.timing.observe += Since(t_obs);
  const auto t_out = Clock::now();
  for (const Observations& o : outs) {
    for (const ObservationTable& t : o.tables) writer_->WriteTable(t);
    for (const auto& [path, a] : o.arrays) writer_->WriteArray(path, a);
    for (const std::string& n : o.notes) sum_.warning_messages.push_back(n);
  }
  sum_.timing.output += Since(t_out);
}

// The final /meta, the file in place, the checkpoint gone; the summary's counters.
void SceneRun::Commit(State* final_state) {
  RunTiming& tm = sum_.timing;
  const auto t_out = Clock::now();
  writer_->WriteMeta(Meta());
  sum_.snapshots = static_cast<std::int64_t>(writer_->frame_count());
  writer_->Commit();
  std::error_code ec;
  std::filesystem::remove(ckpt_path_, ec);
  tm.output += Since(t_out);

  sum_.completed = true;
  sum_.steps = state_.step;
  sum_.checkpoints = book_.checkpoints;
  sum_.warnings = state_.warnings;
  tm.pair = state_.timing.pair;
  tm.wall = state_.timing.wall;
  tm.integrate = state_.timing.integrate;
  tm.neighbor = state_.timing.neighbor;
  sum_.wall_seconds = Since(t_start_);
  const std::int64_t steps_here = total_rot_ - r_begin_;
  const double secs = scene_.tumbler ? sum_.rotation_wall_seconds : sum_.wall_seconds;
  sum_.particle_steps_per_second = static_cast<double>(state_.n_moving) * steps_here / std::max(1e-9, secs);
  sum_.settled = scene_.tumbler.has_value();
  sum_.settle_converged = book_.settle_converged;
  sum_.settle_steps = book_.settle_steps;
  sum_.settle_time = book_.settle_time;
  sum_.settled_level = book_.settled_level;
  sum_.predicted_level = book_.predicted_level;
  sum_.achieved_fill = book_.achieved_fill;
  sum_.fill_settles = static_cast<int>(book_.fill_settles);
  sum_.band_particles = book_.band_count;
  if (final_state) *final_state = std::move(state_);
}

RunSummary SceneRun::Run(State* final_state) {
  sum_.contact = scene_.contact;
  sum_.dt = scene_.integration.dt;
  for (const std::string& w : scene_.contact.warnings) sum_.warning_messages.push_back(w);
  ChooseThreads();
  built_ = BuildScene(scene_, threads_);  // InputError before any file exists
  dt_ = built_.model.dt;
  CountSteps();
  ckpt_path_ = CheckpointPath(opt_.output);
  wopt_.resumable = ckpt_every_ > 0;
  wopt_.author = opt_.author;
  book_.threads = threads_;
  have_ckpt_ = opt_.resume && ckpt_every_ > 0 && std::filesystem::exists(ckpt_path_);
  prog_.explicit_scene = !scene_.tumbler;
  guard_.emplace(built_.model);
  if (have_ckpt_)
    ResumeFromCheckpoint();
  else
    StartFresh();
  NoteEffectsAndWarnings();
  MakeObserverSet();

  const auto t_out = Clock::now();
  if (!have_ckpt_) {
    writer_->WriteMeta(Meta());
    AppendSnapshot(*writer_, built_.model, state_, 0.0);
  }
  sum_.timing.output += Since(t_out);
  if (!have_ckpt_) ObserveDue(0, 0.0);
  if (!RotateToEnd(final_state)) return sum_;
  WriteObservations();
  Commit(final_state);
  return sum_;
}

}  // namespace

RunSummary RunScene(const Scene& scene, const RunOptions& opt, State* final_state) {
  std::string why;
  if (!opt.IsValid(&why)) throw InputError(why);
  return SceneRun(scene, opt).Run(final_state);
}

}  // namespace tumbler::sim
