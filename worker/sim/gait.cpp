#include "worker/sim/gait.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

namespace ero {
namespace {

constexpr double kPi = std::numbers::pi;
// A joint oscillates when its main angle swings at least this far about its mean, rad.
constexpr double kMinAmplitude = 0.1;
// Frequencies searched for a joint's beat, Hz (the oscillators of Table 2.2 beat at 1/1.5 Hz
// per unit of input; the effector average passes little above a few hertz).
constexpr double kMaxFrequency = 4.0;
// A neighbour follows a joint's beat when it swings at that frequency at least this share of
// its own strongest beat.
constexpr double kFollowShare = 0.5;
// A driven joint: some torque above this share of its torque at effector value 1.
constexpr double kDrivenShare = 0.01;

// The series with its mean and linear trend removed.
std::vector<double> Detrended(const std::vector<float>& x) {
  const std::size_t n = x.size();
  std::vector<double> out(x.begin(), x.end());
  if (n < 2) return out;
  double mt = 0.0, mx = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    mt += static_cast<double>(k);
    mx += out[k];
  }
  mt /= static_cast<double>(n);
  mx /= static_cast<double>(n);
  double stx = 0.0, stt = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) - mt;
    stx += t * (out[k] - mx);
    stt += t * t;
  }
  const double slope = stt > 0.0 ? stx / stt : 0.0;
  for (std::size_t k = 0; k < n; ++k) out[k] -= mx + slope * (static_cast<double>(k) - mt);
  return out;
}

// The series' Fourier coefficient at `f` Hz, normalised so that |X| is the amplitude of a
// sinusoid at f: X = (2/n) sum x_k exp(-i 2 pi f k dt).
std::complex<double> Coefficient(const std::vector<double>& x, double f, double dt) {
  const std::complex<double> turn = std::polar(1.0, -2.0 * kPi * f * dt);
  std::complex<double> phasor = 1.0, sum = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sum += x[k] * phasor;
    phasor *= turn;
    if ((k & 63) == 63) phasor /= std::abs(phasor);  // (keeps the recurrence on the unit circle)
  }
  return sum * (2.0 / static_cast<double>(x.size()));
}

struct Beat {
  double frequency = 0.0;
  std::complex<double> coefficient;
  bool oscillates = false;
};

// A joint's strongest beat: the DFT bin of largest amplitude between two cycles per series and
// kMaxFrequency (below the samples' Nyquist frequency, where beats alias).
Beat StrongestBeat(const std::vector<double>& x, double dt) {
  Beat beat;
  const double duration = static_cast<double>(x.size()) * dt;
  if (x.size() < 8 || duration <= 0.0) return beat;
  const double bin = 1.0 / duration;
  const double highest = std::min(kMaxFrequency, 0.5 / dt - bin);
  for (int k = 2; k * bin <= highest; ++k) {
    const double f = k * bin;
    const std::complex<double> c = Coefficient(x, f, dt);
    if (std::abs(c) > std::abs(beat.coefficient)) {
      beat.frequency = f;
      beat.coefficient = c;
    }
  }
  beat.oscillates = std::abs(beat.coefficient) >= kMinAmplitude;
  return beat;
}

}  // namespace

int TravellingWaveJoints(const std::vector<std::vector<float>>& samples,
                         const std::vector<int>& parents, double dt) {
  const std::size_t n = samples.size();
  std::vector<std::vector<double>> series(n);
  std::vector<Beat> beats(n);
  for (std::size_t j = 0; j < n; ++j) {
    series[j] = Detrended(samples[j]);
    beats[j] = StrongestBeat(series[j], dt);
  }
  // Per joint and direction of the lag (0: the child behind, 1: ahead): the longest chain of
  // travelling links ending at it.
  std::vector<std::array<int, 2>> chain(n, {1, 1});
  int longest = 0;
  // Parents come before their children (parts are in depth-first preorder).
  for (std::size_t c = 0; c < n; ++c) {
    const int p = parents[c];
    if (p < 0 || !beats[c].oscillates || !beats[p].oscillates) continue;
    // The child at its parent's beat.
    const std::complex<double> follow = Coefficient(series[c], beats[p].frequency, dt);
    if (std::abs(follow) < kFollowShare * std::abs(beats[c].coefficient)) continue;
    const double lag = std::arg(follow * std::conj(beats[p].coefficient));
    const double size = std::abs(lag);
    if (size < kPi / 6.0 || size > 5.0 * kPi / 6.0) continue;  // in phase or in anti-phase
    const int way = lag < 0.0 ? 0 : 1;
    chain[c][way] = chain[static_cast<std::size_t>(p)][way] + 1;
    longest = std::max(longest, chain[c][way]);
  }
  return longest;
}

GaitTracker::GaitTracker(std::vector<int> parents, std::vector<int> dofs)
    : parents_(std::move(parents)), driven_(parents_.size(), false) {
  for (std::size_t i = 0; i < parents_.size(); ++i) {
    first_dof_.push_back(static_cast<int>(dofs_.size()));
    dof_count_.push_back(dofs[i]);
    for (int d = 0; d < dofs[i]; ++d) {
      Dof dof;
      dof.part = static_cast<int>(i);
      dof.dof = d;
      dofs_.push_back(std::move(dof));
    }
  }
}

void GaitTracker::Reserve(int steps) {
  const auto samples = static_cast<std::size_t>(steps / kSampleSteps + 2);
  for (Dof& d : dofs_) d.samples.reserve(samples);
}

void GaitTracker::OnAngle(int part, int dof, double angle) {
  Dof& d = dofs_[static_cast<std::size_t>(first_dof_[static_cast<std::size_t>(part)] + dof)];
  if (step_ == 0) {
    d.last = d.unwrapped = d.low = d.high = angle;
  } else {
    // A step turns a joint far less than half a turn (the watchdog's spin limit is 0.5 rad a
    // step), so a jump by more than pi is the reading wrapping round.
    double change = angle - d.last;
    if (change > kPi) change -= 2.0 * kPi;
    if (change < -kPi) change += 2.0 * kPi;
    d.unwrapped += change;
    d.last = angle;
    d.low = std::min(d.low, d.unwrapped);
    d.high = std::max(d.high, d.unwrapped);
  }
  if (step_ % kSampleSteps == 0 && d.samples.size() < d.samples.capacity()) {
    d.samples.push_back(static_cast<float>(d.unwrapped));
  }
}

void GaitTracker::NextStep() { ++step_; }

void GaitTracker::OnTorque(int part, double share) {
  if (std::abs(share) > kDrivenShare) driven_[static_cast<std::size_t>(part)] = true;
}

Gait GaitTracker::Summary(int steps_per_second) const {
  Gait gait;
  gait.max_gap = max_gap_;
  for (bool d : driven_) gait.driven_joints += d ? 1 : 0;
  for (const Dof& d : dofs_) gait.max_turn = std::max(gait.max_turn, d.high - d.low);

  // The wave: per jointed part, its DOF that swings most, after the settling time.
  const double dt = kSampleSteps / static_cast<double>(steps_per_second);
  const auto skip = static_cast<std::size_t>(kSettleSeconds / dt);
  std::vector<std::vector<float>> samples;
  std::vector<int> joint_parents;
  std::vector<int> joint_of(parents_.size(), -1);
  for (std::size_t i = 0; i < parents_.size(); ++i) {
    if (parents_[i] < 0 || dof_count_[i] == 0 || !driven_[i]) continue;
    const Dof* main = nullptr;
    double widest = -1.0;
    for (int k = 0; k < dof_count_[i]; ++k) {
      const Dof& d = dofs_[static_cast<std::size_t>(first_dof_[i] + k)];
      if (d.high - d.low > widest) {
        widest = d.high - d.low;
        main = &d;
      }
    }
    // A rotor's angle climbs without a beat, and a joint whose angle never spans 1.5 x
    // kMinAmplitude has none as strong (a square wave's beat is 4/pi of its half span): neither
    // is part of a wave, and neither costs a spectrum.
    const double range = main->high - main->low;
    if (range > kRotorTurn || range < 1.5 * kMinAmplitude || main->samples.size() <= skip + 8) {
      continue;
    }
    joint_of[i] = static_cast<int>(samples.size());
    samples.emplace_back(main->samples.begin() + static_cast<std::ptrdiff_t>(skip),
                         main->samples.end());
    joint_parents.push_back(joint_of[static_cast<std::size_t>(parents_[i])]);
  }
  gait.wave_joints = TravellingWaveJoints(samples, joint_parents, dt);
  return gait;
}

}  // namespace ero
