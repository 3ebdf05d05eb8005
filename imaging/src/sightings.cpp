#include "tumbler/imaging/sightings.h"

#include <algorithm>
#include <limits>
#include <map>

namespace tumbler::imaging {

bool LinkOptions::IsValid(std::string* why) const {
  if (!(max_link_distance > 0)) {
    if (why) *why = "max_link_distance must be > 0 px";
    return false;
  }
  if (max_gap < 0) {
    if (why) *why = "max_gap must be >= 0 frames";
    return false;
  }
  if (min_detections < 1) {
    if (why) *why = "min_detections must be >= 1";
    return false;
  }
  return true;
}

SightingLinker::SightingLinker(LinkOptions options, double fps) : options_(options), fps_(fps) {}

Eigen::Vector2d SightingLinker::Track::Predict(std::int64_t frame) const {
  const Detection& b = dets.back();
  Eigen::Vector2d p(b.x, b.y);
  if (dets.size() >= 2) {
    const Detection& a = dets[dets.size() >= 4 ? dets.size() - 4 : 0];
    const double df = static_cast<double>(b.frame - a.frame);
    if (df > 0) p += (Eigen::Vector2d(b.x - a.x, b.y - a.y) / df) * static_cast<double>(frame - b.frame);
  }
  return p;
}

void SightingLinker::Close(Track& t) {
  if (static_cast<int>(t.dets.size()) < options_.min_detections) return;
  Sighting s;
  s.id = t.dets.front().id;
  s.first_frame = t.dets.front().frame;
  s.last_frame = t.dets.back().frame;
  s.detections = static_cast<int>(t.dets.size());
  int nw = 0;
  // Mean position; velocity by least squares on frame number.
  double mf = 0;
  for (const Detection& d : t.dets) {
    s.x += d.x;
    s.y += d.y;
    mf += static_cast<double>(d.frame);
    if (d.wall_ok) {
      s.z += d.z;
      s.phi += d.phi;
      ++nw;
    }
  }
  const double n = static_cast<double>(t.dets.size());
  s.x /= n;
  s.y /= n;
  mf /= n;
  double sff = 0, sfx = 0, sfy = 0;
  for (const Detection& d : t.dets) {
    const double f = static_cast<double>(d.frame) - mf;
    sff += f * f;
    sfx += f * (d.x - s.x);
    sfy += f * (d.y - s.y);
  }
  if (sff > 0) {
    s.vx = sfx / sff;
    s.vy = sfy / sff;
  }
  s.t_mid = 0.5 * static_cast<double>(s.first_frame + s.last_frame) / fps_;
  if (nw > 0) {
    s.wall_ok = true;
    s.z /= nw;
    s.phi /= nw;
  }
  done_.push_back(s);
}

void SightingLinker::Add(const std::vector<Detection>& dets, std::int64_t frame) {
  // Close tracks that can no longer be continued.
  for (auto it = open_.begin(); it != open_.end();) {
    if (frame - it->last_frame() > options_.max_gap + 1) {
      Close(*it);
      it = open_.erase(it);
    } else {
      ++it;
    }
  }
  // Greedy assignment, nearest pairs first.
  struct Cand {
    double d;
    std::size_t det, track;
  };
  std::vector<Cand> cands;
  for (std::size_t i = 0; i < dets.size(); ++i)
    for (std::size_t k = 0; k < open_.size(); ++k) {
      if (open_[k].last_frame() >= frame) continue;
      const double d = (open_[k].Predict(frame) - Eigen::Vector2d(dets[i].x, dets[i].y)).norm();
      if (d <= options_.max_link_distance) cands.push_back({d, i, k});
    }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.d < b.d; });
  std::vector<bool> det_used(dets.size(), false), track_used(open_.size(), false);
  for (const Cand& c : cands) {
    if (det_used[c.det] || track_used[c.track]) continue;
    det_used[c.det] = track_used[c.track] = true;
    open_[c.track].dets.push_back(dets[c.det]);
  }
  for (std::size_t i = 0; i < dets.size(); ++i) {
    if (det_used[i]) continue;
    Track t;
    t.dets.push_back(dets[i]);
    open_.push_back(std::move(t));
  }
}

std::vector<Eigen::Vector2d> SightingLinker::Predictions(std::int64_t frame) const {
  std::vector<Eigen::Vector2d> p;
  for (const Track& t : open_)
    if (frame - t.last_frame() <= options_.max_gap + 1) p.push_back(t.Predict(frame));
  return p;
}

std::vector<Sighting> SightingLinker::Finish() {
  for (Track& t : open_) Close(t);
  open_.clear();
  std::vector<Sighting> out = std::move(done_);
  done_.clear();
  std::sort(out.begin(), out.end(), [](const Sighting& a, const Sighting& b) {
    return a.first_frame < b.first_frame || (a.first_frame == b.first_frame && a.y < b.y);
  });
  return out;
}

void SortSightings(std::vector<Sighting>* s) {
  std::stable_sort(s->begin(), s->end(), [](const Sighting& a, const Sighting& b) {
    return a.first_frame < b.first_frame || (a.first_frame == b.first_frame && a.id < b.id);
  });
}

std::vector<Sighting> LinkSightings(const std::vector<Detection>& detections, const LinkOptions& options, double fps) {
  std::map<std::int64_t, std::map<std::int64_t, std::vector<Detection>>> by_id;
  for (const Detection& d : detections) by_id[d.id][d.frame].push_back(d);
  std::vector<Sighting> out;
  for (const auto& [id, by_frame] : by_id) {
    SightingLinker linker(options, fps);
    for (const auto& [frame, dets] : by_frame) linker.Add(dets, frame);
    const std::vector<Sighting> s = linker.Finish();
    out.insert(out.end(), s.begin(), s.end());
  }
  SortSightings(&out);
  return out;
}

}  // namespace tumbler::imaging
