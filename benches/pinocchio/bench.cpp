// Pinocchio baseline for kinserve's benches/core.rs: the same robots, tip frames and
// operations, single thread, timed with std::chrono.
//
// Built by benches/pinocchio/run.sh against the headers and libraries of the PyPI
// package `pin` (its cmeel.prefix), twice:
//   bench-inline  every Pinocchio template compiled here (-O3 -march=native)
//   bench-lib     -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION: the algorithms run from the
//                 precompiled instances in libpinocchio_default.so (the wheel's own flags)
//
// Models are loaded with Model::loadFromBinary from files written by gen_models.py, so
// no URDF parser (urdfdom headers) is needed. Each model is first checked against the
// reference values gen_models.py computed in Python (tip pose, Jacobian, gravity, tip
// twist and Jacobian time derivative at (q, q̇)).
//
// Output: one JSON object per line,
//   {"variant", "robot", "op", "ns", "min_ns", "max_ns", "reps", "iters", "items"}
// where ns is the median over `reps` repetitions of `iters` calls, per configuration
// (per matrix for the SVDs), in nanoseconds.
//
// Usage: bench-{inline,lib} MODEL_DIR [--reps N] [--target-ms T] [--quick]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/serialization.hpp"

#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
static const char * VARIANT = "lib";
#else
static const char * VARIANT = "inline";
#endif

using pinocchio::Data;
using pinocchio::FrameIndex;
using pinocchio::JointIndex;
using pinocchio::Model;

// Keeps the compiler from proving a result unused (as criterion's black_box does):
// the pointer escapes and memory is clobbered, at no run-time cost.
template<typename T>
static inline void escape(const T * p)
{
  asm volatile("" : : "g"(p) : "memory");
}
static inline void clobber()
{
  asm volatile("" : : : "memory");
}

static std::vector<std::string> split(const std::string & s, char sep)
{
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in(s);
  while (std::getline(in, cur, sep))
    out.push_back(cur);
  return out;
}

static std::vector<double> parse_list(const std::string & s)
{
  std::vector<double> v;
  for (const auto & x : split(s, ','))
    if (!x.empty())
      v.push_back(std::strtod(x.c_str(), nullptr));
  return v;
}

struct Robot
{
  std::string label, file, tip;
  FrameIndex fid = 0;
  int nq = 0, nv = 0;
  std::vector<double> lo, hi;
  Model model;
};

// Pinocchio 4.1.0's Model deserialization leaves a mimic joint's extended sizes
// (m_nqExtended, m_nvExtended) at -1 (they are not archived), so Data built from a
// loaded model with a mimic joint is broken. Rebuild each mimic joint from its archived
// parts (mimicking joint model, mimicked joint, scaling, offset) with the public
// constructor, which recomputes them, and restore its indexes.
static void repair_mimic_joints(Model & model)
{
  for (JointIndex i = 1; i < (JointIndex)model.njoints; ++i)
  {
    if (model.joints[i].shortname() != "JointModelMimic")
      continue;
    const pinocchio::JointModelMimic & old =
      boost::get<pinocchio::JointModelMimic>(model.joints[i].toVariant());
    const JointIndex mimicked = old.jmodel().id();
    pinocchio::JointModelMimic fixed(old.jmodel(), model.joints[mimicked], old.scaling(), old.offset());
    fixed.setIndexes(i, 0, 0, old.idx_vExtended());
    model.joints[i] = fixed;
  }
}

static std::vector<Robot> load_robots(const std::string & dir)
{
  std::vector<Robot> robots;
  std::ifstream in(dir + "/models.tsv");
  if (!in)
  {
    std::cerr << "cannot read " << dir << "/models.tsv (run gen_models.py)\n";
    std::exit(2);
  }
  std::string line;
  while (std::getline(in, line))
  {
    if (line.empty())
      continue;
    auto f = split(line, '\t');
    Robot r;
    r.label = f[0];
    r.file = f[1];
    r.tip = f[2];
    r.fid = (FrameIndex)std::stoul(f[3]);
    r.nq = std::stoi(f[4]);
    r.nv = std::stoi(f[5]);
    r.lo = parse_list(f[6]);
    r.hi = parse_list(f[7]);
    r.model.loadFromBinary(dir + "/" + r.label + ".bin");
    repair_mimic_joints(r.model);
    if (r.model.nq != r.nq || r.model.nv != r.nv || r.model.frames[r.fid].name != r.tip)
    {
      std::cerr << r.label << ": loaded model does not match models.tsv\n";
      std::exit(2);
    }
    robots.push_back(std::move(r));
  }
  return robots;
}

static double max_abs_diff(const double * a, const std::vector<double> & b, size_t n)
{
  if (b.size() != n)
    return INFINITY;
  double m = 0;
  for (size_t i = 0; i < n; ++i)
    m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

// Recomputes the Python reference values from the loaded model.
static void check_robots(const std::string & dir, std::vector<Robot> & robots)
{
  std::ifstream in(dir + "/check.tsv");
  std::string line;
  size_t checked = 0;
  while (std::getline(in, line))
  {
    if (line.empty())
      continue;
    auto f = split(line, '\t');
    for (auto & r : robots)
    {
      if (r.label != f[0])
        continue;
      Data data(r.model);
      std::vector<double> qv = parse_list(f[1]);
      Eigen::VectorXd q = Eigen::Map<Eigen::VectorXd>(qv.data(), (Eigen::Index)qv.size());
      Data::Matrix6x J = Data::Matrix6x::Zero(6, r.nv);
      pinocchio::computeFrameJacobian(r.model, data, q, r.fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
      Eigen::Matrix<double, 4, 4, Eigen::RowMajor> pose = data.oMf[r.fid].toHomogeneousMatrix();
      Eigen::VectorXd tau = pinocchio::computeGeneralizedGravity(r.model, data, q);
      std::vector<double> vv = parse_list(f.size() > 5 ? f[5] : "");
      if (vv.size() != (size_t)r.nv)
      {
        std::cerr << r.label << ": check.tsv has no qdot (re-run gen_models.py)\n";
        std::exit(3);
      }
      Eigen::VectorXd v = Eigen::Map<Eigen::VectorXd>(vv.data(), r.nv);
      pinocchio::forwardKinematics(r.model, data, q, v);
      Eigen::Matrix<double, 6, 1> twist =
        pinocchio::getFrameVelocity(r.model, data, r.fid, pinocchio::LOCAL_WORLD_ALIGNED)
          .toVector();
      Data::Matrix6x dJ = Data::Matrix6x::Zero(6, r.nv);
      pinocchio::computeJointJacobiansTimeVariation(r.model, data, q, v);
      pinocchio::getFrameJacobianTimeVariation(
        r.model, data, r.fid, pinocchio::LOCAL_WORLD_ALIGNED, dJ);
      double e = std::max(
        {max_abs_diff(pose.data(), parse_list(f[2]), 16),
         max_abs_diff(J.data(), parse_list(f[3]), (size_t)(6 * r.nv)),
         max_abs_diff(tau.data(), parse_list(f[4]), (size_t)r.nv),
         max_abs_diff(twist.data(), parse_list(f[6]), 6),
         max_abs_diff(dJ.data(), parse_list(f[7]), (size_t)(6 * r.nv))});
      if (!(e < 1e-9))
      {
        std::cerr << r.label << ": loaded model disagrees with Python by " << e << "\n";
        std::exit(3);
      }
      ++checked;
    }
  }
  if (checked != robots.size())
  {
    std::cerr << "check.tsv covers " << checked << " of " << robots.size() << " robots\n";
    std::exit(3);
  }
}

// Seeded random configurations within the limits, ranges clipped to [-3.2, 3.2] as in
// benches/core.rs (the generators differ: only the distribution is the same).
static std::vector<Eigen::VectorXd> random_qs(const Robot & r, size_t n, uint64_t seed)
{
  std::mt19937_64 gen(seed);
  std::vector<Eigen::VectorXd> qs;
  for (size_t k = 0; k < n; ++k)
  {
    Eigen::VectorXd q(r.nq);
    for (int i = 0; i < r.nq; ++i)
    {
      double lo = std::max(r.lo[i], -3.2), hi = std::min(r.hi[i], 3.2);
      q[i] = hi > lo ? std::uniform_real_distribution<double>(lo, hi)(gen) : lo;
    }
    qs.push_back(q);
  }
  return qs;
}

// Seeded random joint velocities, components uniform in [-1, 1) as benches/core.rs's
// `qdots` (the generators differ: only the distribution is the same).
static std::vector<Eigen::VectorXd> random_vs(const Robot & r, size_t n, uint64_t seed)
{
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::VectorXd> vs;
  for (size_t k = 0; k < n; ++k)
  {
    Eigen::VectorXd v(r.nv);
    for (int i = 0; i < r.nv; ++i)
      v[i] = u(gen);
    vs.push_back(v);
  }
  return vs;
}

struct Options
{
  int reps = 15;
  double target_ms = 20.0; // length of one repetition
  double warmup_ms = 200.0;
};

// Times f(), which processes `items` configurations per call: warm-up, calibration of
// the number of calls per repetition, then `reps` repetitions. Prints one JSON line.
template<typename F>
static void run(
  const Options & o, const std::string & robot, const std::string & op, size_t items, F && f)
{
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  size_t calls = 0;
  while (std::chrono::duration<double, std::milli>(clock::now() - t0).count() < o.warmup_ms)
  {
    f();
    ++calls;
  }
  double per_call_ms =
    std::chrono::duration<double, std::milli>(clock::now() - t0).count() / (double)calls;
  size_t iters = std::max<size_t>(1, (size_t)(o.target_ms / per_call_ms));
  std::vector<double> ns;
  for (int rep = 0; rep < o.reps; ++rep)
  {
    auto a = clock::now();
    for (size_t i = 0; i < iters; ++i)
      f();
    auto b = clock::now();
    ns.push_back(
      std::chrono::duration<double, std::nano>(b - a).count() / (double)(iters * items));
  }
  std::sort(ns.begin(), ns.end());
  double median = ns.size() % 2 ? ns[ns.size() / 2]
                                : 0.5 * (ns[ns.size() / 2 - 1] + ns[ns.size() / 2]);
  std::printf(
    "{\"variant\":\"%s\",\"robot\":\"%s\",\"op\":\"%s\",\"ns\":%.3f,\"min_ns\":%.3f,"
    "\"max_ns\":%.3f,\"reps\":%d,\"iters\":%zu,\"items\":%zu}\n",
    VARIANT, robot.c_str(), op.c_str(), median, ns.front(), ns.back(), o.reps, iters, items);
  std::fflush(stdout);
}

static const size_t NUM_CONFIGS = 256; // as benches/core.rs
static const Eigen::DecompositionOptions THIN = (Eigen::DecompositionOptions)(
  Eigen::ComputeThinU | Eigen::ComputeThinV);

static void bench_robot(const Options & o, const Robot & r, uint64_t seed)
{
  const Model & model = r.model;
  Data data(model);
  const auto qs = random_qs(r, NUM_CONFIGS, seed);
  const FrameIndex fid = r.fid;
  size_t i = 0;
  auto next = [&]() -> const Eigen::VectorXd & { return qs[(i++) % NUM_CONFIGS]; };

  // FK of all joints + placement of the tip frame.
  run(o, r.label, "fk", 1, [&] {
    pinocchio::forwardKinematics(model, data, next());
    const auto & M = pinocchio::updateFramePlacement(model, data, fid);
    escape(&M);
  });

  // FK along the tip's support + tip placement + tip Jacobian, LOCAL_WORLD_ALIGNED.
  Data::Matrix6x J = Data::Matrix6x::Zero(6, model.nv);
  run(o, r.label, "fk_jacobian", 1, [&] {
    pinocchio::computeFrameJacobian(
      model, data, next(), fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
    escape(J.data());
    escape(&data.oMf[fid]);
  });

  // Informational: FK of all joints + all joint Jacobians, then the tip's (the
  // "compute everything" pattern, closer to what kinserve's FK does for every link).
  run(o, r.label, "fk_jacobian_all_joints", 1, [&] {
    pinocchio::computeJointJacobians(model, data, next());
    pinocchio::updateFramePlacement(model, data, fid);
    pinocchio::getFrameJacobian(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
    escape(J.data());
    escape(&data.oMf[fid]);
  });

  // FK + gravity torque (RNEA with q̇ = q̈ = 0).
  run(o, r.label, "gravity", 1, [&] {
    const auto & tau = pinocchio::computeGeneralizedGravity(model, data, next());
    escape(tau.data());
  });

  // FK + tip Jacobian + thin SVD (U, Σ, V) of the 6×nv Jacobian.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(6, model.nv, THIN);
  Eigen::MatrixXd Jd(6, model.nv);
  run(o, r.label, "singularity", 1, [&] {
    pinocchio::computeFrameJacobian(
      model, data, next(), fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
    Jd = J;
    svd.compute(Jd, THIN);
    escape(svd.singularValues().data());
    escape(svd.matrixU().data());
    escape(svd.matrixV().data());
  });

  // Tip twist at (q, q̇), LOCAL_WORLD_ALIGNED ([v; ω], v of the frame's origin): FK of
  // all joints with their velocities, then the frame's twist from its joint's. This is
  // the cheapest correct sequence: getFrameVelocity reads oMi and v of the parent joint
  // and the frame's fixed placement, not data.oMf, so no updateFramePlacement.
  const auto vs = random_vs(r, NUM_CONFIGS, seed + 500);
  run(o, r.label, "frame_velocity", 1, [&] {
    const size_t k = (i++) % NUM_CONFIGS;
    pinocchio::forwardKinematics(model, data, qs[k], vs[k]);
    const pinocchio::Motion tw =
      pinocchio::getFrameVelocity(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED);
    escape(&tw);
  });

  // Informational: the same with the tip placement updated as well (oMf[tip]).
  run(o, r.label, "frame_velocity_with_placement", 1, [&] {
    const size_t k = (i++) % NUM_CONFIGS;
    pinocchio::forwardKinematics(model, data, qs[k], vs[k]);
    const auto & M = pinocchio::updateFramePlacement(model, data, fid);
    const pinocchio::Motion tw =
      pinocchio::getFrameVelocity(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED);
    escape(&M);
    escape(&tw);
  });

  // Tip Jacobian time derivative at (q, q̇), LOCAL_WORLD_ALIGNED: placements,
  // velocities, J and dJ of all joints, then the tip's dJ. The cheapest correct
  // sequence: getFrameJacobianTimeVariation sets data.oMf[tip] itself, so no
  // updateFramePlacements.
  Data::Matrix6x dJ = Data::Matrix6x::Zero(6, model.nv);
  run(o, r.label, "jacobian_derivative", 1, [&] {
    const size_t k = (i++) % NUM_CONFIGS;
    pinocchio::computeJointJacobiansTimeVariation(model, data, qs[k], vs[k]);
    pinocchio::getFrameJacobianTimeVariation(
      model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, dJ);
    escape(dJ.data());
  });

  // Informational: the same with every frame's placement updated in between.
  run(o, r.label, "jacobian_derivative_all_frames", 1, [&] {
    const size_t k = (i++) % NUM_CONFIGS;
    pinocchio::computeJointJacobiansTimeVariation(model, data, qs[k], vs[k]);
    pinocchio::updateFramePlacements(model, data);
    pinocchio::getFrameJacobianTimeVariation(
      model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED, dJ);
    escape(dJ.data());
  });

  // SVD only, of precomputed tip Jacobians.
  std::vector<Eigen::MatrixXd> jacs;
  for (const auto & q : qs)
  {
    pinocchio::computeFrameJacobian(model, data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
    jacs.push_back(J);
  }
  const std::string shape = "6x" + std::to_string(model.nv);
  run(o, r.label, "svd_jacobian_" + shape, 1, [&] {
    svd.compute(jacs[(i++) % NUM_CONFIGS], THIN);
    escape(svd.singularValues().data());
    escape(svd.matrixU().data());
    escape(svd.matrixV().data());
  });
}

// Batched FK: B tip poses, written row-major (16 values each) as kinserve's batch does.
static void bench_batch(const Options & o, const Robot & r, size_t batch, uint64_t seed)
{
  const Model & model = r.model;
  Data data(model);
  const auto qs = random_qs(r, NUM_CONFIGS, seed);
  std::vector<double> qflat;
  for (size_t b = 0; b < batch; ++b)
    for (int k = 0; k < r.nq; ++k)
      qflat.push_back(qs[b % NUM_CONFIGS][k]);
  std::vector<double> out(batch * 16);
  Eigen::VectorXd q(r.nq);
  run(o, r.label, "batch_fk_" + std::to_string(batch), batch, [&] {
    for (size_t b = 0; b < batch; ++b)
    {
      q = Eigen::Map<const Eigen::VectorXd>(qflat.data() + b * r.nq, r.nq);
      pinocchio::forwardKinematics(model, data, q);
      const auto & M = pinocchio::updateFramePlacement(model, data, r.fid);
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(out.data() + 16 * b) =
        M.toHomogeneousMatrix();
    }
    escape(out.data());
  });

  // Batched FK + Jacobian: B tip poses and 6×nv tip Jacobians (LOCAL_WORLD_ALIGNED),
  // written out row-major as kinserve's batch does.
  std::vector<double> jout(batch * 6 * model.nv);
  Data::Matrix6x J = Data::Matrix6x::Zero(6, model.nv);
  run(o, r.label, "batch_fk_jacobian_" + std::to_string(batch), batch, [&] {
    for (size_t b = 0; b < batch; ++b)
    {
      q = Eigen::Map<const Eigen::VectorXd>(qflat.data() + b * r.nq, r.nq);
      pinocchio::computeFrameJacobian(model, data, q, r.fid, pinocchio::LOCAL_WORLD_ALIGNED, J);
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(out.data() + 16 * b) =
        data.oMf[r.fid].toHomogeneousMatrix();
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        jout.data() + 6 * model.nv * b, 6, model.nv) = J;
    }
    escape(out.data());
    escape(jout.data());
  });
}

// SVD of seeded random m×n matrices with entries in [-1, 1), four of them cycled
// through, as benches/core.rs `svd/6x7` and `singular_values/6x7` do.
static void bench_random_svd(const Options & o, int m, int n)
{
  std::mt19937_64 gen(1000 * m + n);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::MatrixXd> mats;
  for (int k = 0; k < 4; ++k)
  {
    Eigen::MatrixXd a(m, n);
    for (int c = 0; c < n; ++c)
      for (int rr = 0; rr < m; ++rr)
        a(rr, c) = u(gen);
    mats.push_back(a);
  }
  const std::string shape = std::to_string(m) + "x" + std::to_string(n);
  size_t i = 0;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, n, THIN);
  run(o, "random", "svd_" + shape, 1, [&] {
    svd.compute(mats[(i++) % mats.size()], THIN);
    escape(svd.singularValues().data());
    escape(svd.matrixU().data());
    escape(svd.matrixV().data());
  });
  Eigen::JacobiSVD<Eigen::MatrixXd> sv(m, n);
  run(o, "random", "singular_values_" + shape, 1, [&] {
    sv.compute(mats[(i++) % mats.size()], 0);
    escape(sv.singularValues().data());
  });
}

int main(int argc, char ** argv)
{
  if (argc < 2)
  {
    std::cerr << "usage: " << argv[0] << " MODEL_DIR [--reps N] [--target-ms T] [--quick]\n";
    return 2;
  }
  const std::string dir = argv[1];
  Options o;
  for (int a = 2; a < argc; ++a)
  {
    std::string s = argv[a];
    if (s == "--reps" && a + 1 < argc)
      o.reps = std::atoi(argv[++a]);
    else if (s == "--target-ms" && a + 1 < argc)
      o.target_ms = std::atof(argv[++a]);
    else if (s == "--quick")
    {
      o.reps = 5;
      o.target_ms = 5;
      o.warmup_ms = 50;
    }
  }
  std::vector<Robot> robots = load_robots(dir);
  check_robots(dir, robots);
  uint64_t seed = 1000;
  for (const auto & r : robots)
    bench_robot(o, r, seed++);
  for (const auto & r : robots)
    if (r.label.rfind("panda", 0) == 0)
      for (size_t batch : {1024, 16384})
        bench_batch(o, r, batch, 2000);
  bench_random_svd(o, 6, 7);
  return 0;
}
