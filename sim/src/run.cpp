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
  const std::string what = explicit_scene ? std::string("run")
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

RunSummary RunScene(const Scene& scene_given, const RunOptions& opt, State* final_state) {
  std::string why;
  if (!opt.IsValid(&why)) throw InputError(why);
  Scene seeded;
  if (opt.seed) {
    seeded = scene_given;
    seeded.seed = *opt.seed;
  }
  const Scene& scene = opt.seed ? seeded : scene_given;
  const auto t_start = Clock::now();
  RunSummary sum;
  sum.contact = scene.contact;
  sum.dt = scene.integration.dt;
  for (const std::string& w : scene.contact.warnings) sum.warning_messages.push_back(w);

  // More threads than cores only makes every step wait (and a huge count would start that many
  // threads): capped at the cores, with a warning. The bits do not depend on the count.
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int threads = std::min(opt.threads, cores);
  if (threads < opt.threads)
    sum.warning_messages.push_back(fmt::format("--threads {}: more than the {} cores of this machine; ran on {}",
                                               opt.threads, cores, threads));
  BuiltScene built = BuildScene(scene, threads);  // InputError before any file exists
  const double dt = built.model.dt;
  // Step counts from the scene's times: the loader refused runs of more than 1e10 steps, and an
  // interval longer than the run is the run (so no conversion overflows).
  const std::int64_t total_rot = std::max<std::int64_t>(1, std::llround(scene.run_time() / dt));
  auto steps_of = [&](double interval) {
    return std::max<std::int64_t>(1, std::llround(std::min(interval / dt, static_cast<double>(total_rot))));
  };
  const std::int64_t K = scene.output.snapshot_interval ? steps_of(*scene.output.snapshot_interval) : total_rot;
  const std::int64_t C = scene.output.checkpoint_interval ? steps_of(*scene.output.checkpoint_interval) : 0;
  const std::filesystem::path ckpt_path = CheckpointPath(opt.output);

  StoreWriterOptions wopt;
  wopt.resumable = C > 0;
  wopt.author = opt.author;

  State state;
  RunBookkeeping book;
  book.threads = threads;
  std::optional<StoreWriter> writer;
  ScopedTemporary partial_until_checkpoint;
  const bool have_ckpt = opt.resume && C > 0 && std::filesystem::exists(ckpt_path);
  Progress prog;
  prog.explicit_scene = !scene.tumbler;
  // The state stays finite and integrable, or the run stops (state_guard.h), keeping the last
  // good checkpoint: checked after every StepN call, before any snapshot or checkpoint.
  StateGuard guard(built.model);
  auto check_state = [&](const State& st) {
    std::error_code ec;
    const std::string outcome = C > 0 && std::filesystem::exists(ckpt_path, ec)
                                    ? "; its last good checkpoint " + ckpt_path.string() + " is kept"
                                    : "; " + opt.output.string() + " was not written";
    guard.Check(st, scene.source_name, outcome);
  };

  if (have_ckpt) {
    // A refilled bed (fill.h SettleToFill) has its own bead count: rebuild the model it fits.
    const int moving = CheckpointMovingParticles(ckpt_path);
    if (scene.tumbler && moving != built.n_bed && moving >= built.n_tracers)
      built = BuildScene(scene, threads, static_cast<std::size_t>(moving - built.n_tracers));
    ReadCheckpoint(ckpt_path, scene.source_text, built.model, &state, &book);
    check_state(state);
    Model& model = built.model;
    book.threads = threads;  // any count resumes bitwise (the engine's sums ignore it)
    for (int i = 0; i < model.n; ++i) model.species[i] = book.species[i];
    model.omega = built.rotation_omega;
    writer.emplace(StoreWriter::Resume(opt.output, state.step, wopt));
    sum.resumed = true;
  } else {
    std::error_code ec;
    std::filesystem::remove(ckpt_path, ec);  // a stale checkpoint of an earlier run
    book.settled_level = std::nan("");
    book.predicted_level = std::nan("");
    book.achieved_fill = std::nan("");
    book.bead_tops_level = std::nan("");
    book.bed_packing = std::nan("");
    if (!scene.tumbler) {
      state = MakeState(built.model, built.x0, built.v0, built.w0);
      check_state(state);
    } else {
      const auto t_settle = Clock::now();
      auto t_this = t_settle;  // start of the current settle
      int current = 0;
      double last = 0.0, t_first = 0.0;  // t_first: the settle's simulated time at t_this
      FilledBed bed = SettleToFill(scene, threads, [&](const State& settling, double t, double t_max, int settle) {
        check_state(settling);
        const int beads = settling.n_moving;
        if (settle != current) {
          current = settle;
          t_this = Clock::now();
          t_first = t;
        }
        if (!opt.progress || Since(t_settle) - last < opt.progress_interval || t <= t_first) return;
        last = Since(t_settle);
        const double el = Since(t_this);
        prog.phase = RunPhase::kSettle;
        prog.settle = settle;
        prog.time = t;
        prog.end_time = t_max;
        prog.step = std::llround(t / dt);
        prog.particle_steps_per_second = beads * ((t - t_first) / dt) / std::max(1e-9, el);
        prog.eta_seconds = (t_max - t) / (t - t_first) * el;  // upper bound (the cap)
        opt.progress(prog);
      });
      built = std::move(bed.built);
      state = std::move(bed.state);
      const SettleSummary& ss = bed.settle;
      book.achieved_fill = bed.fill.achieved_fill;
      book.bead_tops_level = bed.fill.tops;
      book.bed_packing = bed.fill.packing;
      book.initial_beads = static_cast<std::int64_t>(bed.fill.initial_beads);
      book.fill_settles = bed.fill.settles;
      book.settle_steps = ss.steps;
      book.settle_time = ss.time;
      book.settle_converged = ss.converged;
      book.settle_kinetic = ss.kinetic_per_particle;
      book.settle_threshold = ss.threshold;
      book.settled_level = ss.level;
      book.predicted_level = ss.predicted_level;
      if (scene.bed.has_band())
        book.band_count = AssignBand(built.model, state, *scene.bed.band_z1, *scene.bed.band_z2);
      built.model.omega = built.rotation_omega;
    }
    book.rotation_start_step = state.step;
    book.rotation_start_time = state.time;
    writer.emplace(opt.output, wopt);
    // Until the first checkpoint, RUN.h5.partial is nothing --resume could use: a signal removes it.
    if (C > 0) partial_until_checkpoint = ScopedTemporary(writer->temp_path());
  }
  Model& model = built.model;
  sum.particles = built.n_bed;
  sum.wall_particles = built.n_wall_particles;
  sum.tracer_id = built.tracer_id;
  sum.effects = built.effects;
  if (scene.output.snapshot_interval) sum.effects.push_back("snapshots");
  if (scene.output.checkpoint_interval) sum.effects.push_back("checkpoints");
  if (scene.tumbler && scene.fill.match_level) sum.effects.push_back("fill: match_level");
  for (const std::string& e : ActiveEffects(model)) sum.effects.push_back("engine: " + e);
  if (scene.tumbler && std::isfinite(book.achieved_fill) &&
      std::abs(book.achieved_fill - scene.tumbler->fill) > 0.01)
    sum.warning_messages.push_back(fmt::format(
        "fill: the settled free surface stands at {:.4g} m against the {:.4g} m that fill = {:g} predicts, "
        "an achieved fill of {:.3f} ({} beads, bulk packing {:.3f}){}",
        book.settled_level, book.predicted_level, scene.tumbler->fill, book.achieved_fill, built.n_bed,
        book.bed_packing,
        scene.fill.match_level ? fmt::format(" after {} settles", book.fill_settles)
                               : "; [fill] match_level = true refills to the predicted level"));

  // Observers (observer.h): only what [observe] asks for. Without checkpoints they sample the
  // run inline at their own interval. With checkpoints (a run that may be resumed) they are
  // computed at the end from the stored snapshots -- the same frames whether or not the run was
  // interrupted, so a resumed run's observations are bitwise those of an uninterrupted one.
  std::vector<std::unique_ptr<Observer>> observers;
  std::vector<std::string> observer_names, observers_unavailable;
  std::vector<std::int64_t> obs_every;  // steps between inline samples, per observer
  // Frames each observer saw, and how many of those are not among the stored snapshots (an
  // inline observer samples at its own interval): /meta observer.<name>.* say so, and
  // `tumbler observe` knows then why it cannot reproduce the table from the file.
  std::vector<std::int64_t> obs_frames, obs_unstored;
  if (scene.tumbler && scene.observe.any()) {
    TumblerKeys keys;
    keys.tumbler = scene.tumbler->shape;
    keys.fill = scene.tumbler->fill;
    keys.rpm = scene.tumbler->rpm;
    keys.particle_diameter = scene.bed.diameter;
    const ObserverContext ctx = ObserverContext::FromKeys(keys, dt, built.tracer_id);
    observers = MakeObservers(ObserverRequest::FromScene(scene.observe, ctx), ctx, &observers_unavailable);
    obs_frames.assign(observers.size(), 0);
    obs_unstored.assign(observers.size(), 0);
    for (const auto& o : observers) {
      observer_names.push_back(o->name());
      sum.effects.push_back("observer: " + o->name());
      const Sampling sm = o->sampling();
      const double want = C > 0 ? K * dt : sm.interval;  // checkpointed: the snapshots
      obs_every.push_back(std::max<std::int64_t>(1, std::llround(want / dt)));
    }
    if (!observers_unavailable.empty())
      sum.warning_messages.push_back(fmt::format(
          "[observe] {}: not computed (their measurement modules are not in this build yet); the snapshots "
          "are stored for `tumbler observe`",
          fmt::join(observers_unavailable, ", ")));
  }
  const bool observe_inline = !observers.empty() && C == 0;
  if (scene.tumbler && scene.bed.has_band() && book.band_count == 0)
    sum.warning_messages.push_back(fmt::format(
        "[particles] band = [{:g}, {:g}] m: no bead of the settled bed lies in it, the run has no band (the tumbler "
        "spans z in [{:g}, {:g}] m)",
        *scene.bed.band_z1, *scene.bed.band_z2, -Tumbler(scene.tumbler->shape).half_width(),
        Tumbler(scene.tumbler->shape).half_width()));
  if (!book.settle_converged && scene.tumbler)
    sum.warning_messages.push_back(fmt::format(
        "settling stopped at the cap [fill] settle_max_time = {:g} s with kinetic energy {:.3g} J per "
        "particle (threshold {:.3g} J)",
        scene.fill.settle_max_time, book.settle_kinetic, book.settle_threshold));

  // /meta (rewritten at the end with the final counters).
  auto meta = [&]() {
    FileMeta m;
    m.kind = FileKind::kSimulation;
    m.source = scene.source_text;
    m.source_name = scene.source_name;
    m.effects = sum.effects;
    m.extra["contact"] = scene.contact.Describe();
    m.extra["contact_source"] = ToString(scene.contact.source);
    m.extra["contact_warnings"] = fmt::format("{}", fmt::join(scene.contact.warnings, " | "));
    m.extra["dt"] = dt;
    m.extra["seed"] = scene.seed;
    m.extra["seed_source"] = opt.seed ? fmt::format("command line (--seed; the scene says {})", scene_given.seed)
                                      : std::string("scene");
    m.extra["particles"] = built.n_bed;
    m.extra["wall_particles"] = built.n_wall_particles;
    m.extra["rotation_start_step"] = book.rotation_start_step;
    m.extra["warnings"] = state.warnings.Describe();
    m.extra["run_notes"] = fmt::format("{}", fmt::join(sum.warning_messages, " | "));
    if (scene.tumbler) {
      m.extra["settled_level"] = book.settled_level;
      m.extra["predicted_level"] = book.predicted_level;
      m.extra["bead_tops_level"] = book.bead_tops_level;
      m.extra["requested_fill"] = scene.tumbler->fill;
      m.extra["achieved_fill"] = book.achieved_fill;
      m.extra["bed_packing"] = book.bed_packing;
      m.extra["fill_beads_initial"] = book.initial_beads;
      m.extra["fill_settles"] = book.fill_settles;
      m.extra["settle_steps"] = book.settle_steps;
      m.extra["settle_time"] = StepTime(book.settle_steps, dt);  // s, settle_steps x dt
      m.extra["band_particles"] = book.band_count;
      m.extra["tracer_id"] = built.tracer_id;
      m.extra["tracer_ids"] = fmt::format("{}", fmt::join(built.tracer_ids, ","));
      TumblerKeys keys;
      keys.tumbler = scene.tumbler->shape;
      keys.fill = scene.tumbler->fill;
      keys.rpm = scene.tumbler->rpm;
      keys.particle_diameter = scene.bed.diameter;
      keys.band_z1 = scene.bed.band_z1;
      keys.band_z2 = scene.bed.band_z2;
      WriteTumblerKeys(keys, &m);
    }
    m.extra["observers"] = fmt::format("{}", fmt::join(observer_names, ","));
    for (std::size_t j = 0; j < observer_names.size(); ++j) {
      const std::string key = "observer." + observer_names[j];
      m.extra[key + ".from"] = observe_inline ? "inline" : "snapshots";
      m.extra[key + ".frames"] = obs_frames[j];
      m.extra[key + ".frames_not_stored"] = obs_unstored[j];
    }
    return m;
  };

  RunTiming& tm = sum.timing;
  auto t_out = Clock::now();
  if (!have_ckpt) {
    writer->WriteMeta(meta());
    AppendSnapshot(*writer, model, state, 0.0);
  }
  tm.output += Since(t_out);
  auto observe_due = [&](std::int64_t r_now, double t_rel) {
    if (!observe_inline) return;
    std::vector<std::size_t> due;
    for (std::size_t j = 0; j < observers.size(); ++j)
      if (r_now % obs_every[j] == 0 || r_now == total_rot) due.push_back(j);
    if (due.empty()) return;
    const bool stored = r_now % K == 0 || r_now == total_rot;  // a snapshot is written here too
    for (std::size_t j : due) {
      obs_frames[j] += 1;
      if (!stored) obs_unstored[j] += 1;
    }
    const auto t_obs = Clock::now();
    FeedObservers(observers, due, model, state, t_rel);
    tm.observe += Since(t_obs);
  };
  if (!have_ckpt) observe_due(0, 0.0);

  // Rotation phase (or the explicit run).
  const auto t_rot = Clock::now();
  const std::int64_t r_begin = state.step - book.rotation_start_step;
  std::int64_t r = r_begin;
  double last_progress = 0.0;
  prog.phase = RunPhase::kRotate;
  prog.end_time = total_rot * dt;
  while (r < total_rot) {
    std::int64_t next = std::min<std::int64_t>({total_rot, (r / K + 1) * K, r + 200});
    if (C > 0) next = std::min(next, (r / C + 1) * C);
    if (observe_inline)
      for (std::int64_t e : obs_every) next = std::min(next, (r / e + 1) * e);
    StepN(model, state, next - r);
    check_state(state);
    r = next;
    // Times are rotation steps x dt (core/step_time.h), the same for inline observers and
    // snapshots, so a stored time reads back as the literal (300000 x 1e-05 s == 3.0).
    const double t_rel = StepTime(r, dt);
    observe_due(r, t_rel);
    t_out = Clock::now();
    if (r % K == 0 || r == total_rot) AppendSnapshot(*writer, model, state, t_rel);
    if (C > 0 && r % C == 0 && r < total_rot) {
      writer->Flush();
      book.snapshots = static_cast<std::int64_t>(writer->frame_count());
      book.checkpoints += 1;
      book.species = model.species;
      partial_until_checkpoint.Release();  // first: a checkpoint must never be left without its partial
      WriteCheckpoint(ckpt_path, scene.source_text, state, book);
      if (opt.stop_after_checkpoints >= 0 && book.checkpoints >= opt.stop_after_checkpoints) {
        tm.output += Since(t_out);
        sum.completed = false;
        sum.steps = state.step;
        sum.checkpoints = book.checkpoints;
        sum.warnings = state.warnings;
        sum.wall_seconds = Since(t_start);
        if (final_state) *final_state = state;
        return sum;  // the writer keeps RUN.h5.partial (resumable), like after a kill -9
      }
    }
    tm.output += Since(t_out);
    const double el = Since(t_rot);
    if (opt.progress && el - last_progress >= opt.progress_interval) {
      last_progress = el;
      prog.time = r * dt;
      prog.step = state.step;
      prog.particle_steps_per_second = static_cast<double>(state.n_moving) * (r - r_begin) / std::max(1e-9, el);
      prog.eta_seconds = el / std::max<std::int64_t>(1, r - r_begin) * (total_rot - r);
      opt.progress(prog);
    }
  }
  sum.rotation_wall_seconds = Since(t_rot);
  sum.rotation_steps = total_rot;
  sum.simulated_time = total_rot * dt;

  // Observations: finish the inline observers, or compute them from the stored snapshots.
  if (!observers.empty()) {
    const auto t_obs = Clock::now();
    std::vector<Observations> outs;
    if (observe_inline) {
      for (auto& o : observers) outs.push_back(o->Finish());
    } else {
      writer->Flush();
      const StoreReader reader(writer->temp_path());
      ObserveRunSummary os = ObserveStore(reader, observers);
      outs = std::move(os.outputs);
      for (std::size_t j = 0; j < os.frames_used.size() && j < obs_frames.size(); ++j) obs_frames[j] = os.frames_used[j];
      for (const std::string& w : os.warnings) sum.warning_messages.push_back(w);
    }
    tm.observe += Since(t_obs);
    t_out = Clock::now();
    for (const Observations& o : outs) {
      for (const ObservationTable& t : o.tables) writer->WriteTable(t);
      for (const auto& [path, a] : o.arrays) writer->WriteArray(path, a);
      for (const std::string& n : o.notes) sum.warning_messages.push_back(n);
    }
    tm.output += Since(t_out);
  }

  t_out = Clock::now();
  writer->WriteMeta(meta());
  sum.snapshots = static_cast<std::int64_t>(writer->frame_count());
  writer->Commit();
  std::error_code ec;
  std::filesystem::remove(ckpt_path, ec);
  tm.output += Since(t_out);

  sum.completed = true;
  sum.steps = state.step;
  sum.checkpoints = book.checkpoints;
  sum.warnings = state.warnings;
  tm.pair = state.timing.pair;
  tm.wall = state.timing.wall;
  tm.integrate = state.timing.integrate;
  tm.neighbor = state.timing.neighbor;
  sum.wall_seconds = Since(t_start);
  const std::int64_t steps_here = total_rot - r_begin;
  const double secs = scene.tumbler ? sum.rotation_wall_seconds : sum.wall_seconds;
  sum.particle_steps_per_second = static_cast<double>(state.n_moving) * steps_here / std::max(1e-9, secs);
  sum.settled = scene.tumbler.has_value();
  sum.settle_converged = book.settle_converged;
  sum.settle_steps = book.settle_steps;
  sum.settle_time = book.settle_time;
  sum.settled_level = book.settled_level;
  sum.predicted_level = book.predicted_level;
  sum.achieved_fill = book.achieved_fill;
  sum.fill_settles = static_cast<int>(book.fill_settles);
  sum.band_particles = book.band_count;
  if (final_state) *final_state = std::move(state);
  return sum;
}

}  // namespace tumbler::sim
