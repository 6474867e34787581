// _motion_check: the planner's discrete checks in one native call (Python 3 extension).
//
// One call checks every pose of a motion a -> b at n steps, in bisection order, against
// FCL BVHs of the same meshes the Python world holds (Debian libfcl 0.7, OBBRSS, the
// same request as python-fcl's defaults). The poses are the bits of
// geometry.pose.MotionSamples: the same IEEE operations in the same order, no fused
// multiply-adds (built with -ffp-contract=off); numpy's reductions (the 4-term dot and
// einsum's row norms) and sines are matched by the loader's self-check
// (geometry/collision/native.py), which turns this module off when a bit differs.
//
// A pose the native check cannot decide exactly as CollisionWorld.is_free does (the
// bench's convex-hull test, whose numpy product may sum in another order, or a
// non-finite pose) is handed back to Python: status 2 with the pose.
//
// Built by geometry/collision/native_build.py (make native).

#include "common.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

namespace {

using namespace native_common;

using Model = fcl::BVHModel<fcl::OBBRSSd>;
constexpr const char* kCapsule = "motion_check.World";
// CollisionWorld._NO_SUBNORMAL
constexpr double kNoSubnormal = 1.5e-154;

enum Status { kFree = 0, kBlocked = 1, kUndecided = 2 };

struct World {
  std::shared_ptr<Model> moving_geom;
  std::unique_ptr<fcl::CollisionObjectd> moving;
  std::vector<std::shared_ptr<Model>> obstacle_geoms;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacles;
  std::vector<size_t> order;  // the last obstacle hit first
  double ref[3] = {0.0, 0.0, 0.0};
  double radius_pad = 0.0;
  double bench_z = 0.0;
  long long collide_calls = 0;
};

// -- argument reading -----------------------------------------------------------------

std::shared_ptr<Model> build_model(PyObject* verts_obj, PyObject* faces_obj) {
  const MeshBuffers mesh(verts_obj, faces_obj);
  if (!mesh.ok) return nullptr;
  std::vector<fcl::Vector3d> points;
  std::vector<fcl::Triangle> tris;
  points.reserve(static_cast<size_t>(mesh.nv));
  tris.reserve(static_cast<size_t>(mesh.nf));
  for (Py_ssize_t i = 0; i < mesh.nv; ++i)
    points.emplace_back(mesh.v[3 * i], mesh.v[3 * i + 1], mesh.v[3 * i + 2]);
  for (Py_ssize_t i = 0; i < mesh.nf; ++i)
    tris.emplace_back(static_cast<size_t>(mesh.f[3 * i]), static_cast<size_t>(mesh.f[3 * i + 1]),
                      static_cast<size_t>(mesh.f[3 * i + 2]));
  auto model = std::make_shared<Model>();
  // python-fcl's bvh_model: beginModel, one addSubModel, endModel
  model->beginModel(static_cast<int>(mesh.nv), static_cast<int>(mesh.nf));
  model->addSubModel(points, tris);
  model->endModel();
  return model;
}

World* world_of(PyObject* capsule) {
  return static_cast<World*>(PyCapsule_GetPointer(capsule, kCapsule));
}

void free_world(PyObject* capsule) { delete world_of(capsule); }

// -- pose arithmetic (geometry/pose.py's, operation for operation) --------------------

// MotionSamples' constants for a -> b at n steps
struct Motion {
  Slerp k;
  int n = 1;
};

// the pose at s = k / n, 1 <= k <= n - 1
void sample(const Motion& m, int k, const double* ref, double* pose) {
  const double s = static_cast<double>(k) / static_cast<double>(m.n);
  const Slerp& c = m.k;
  double r[4];
  if (c.linear) {
    for (int j = 0; j < 4; ++j) r[j] = c.qa[j] + s * c.diff[j];
  } else {
    const double u = std::sin((1.0 - s) * c.theta);
    const double v = std::sin(s * c.theta);
    for (int j = 0; j < 4; ++j) r[j] = (u * c.qa[j] + v * c.qb[j]) / c.sin_t;
  }
  // numpy's einsum("ij,ij->i") over rows of 4: pairwise
  const double norm2 = (r[0] * r[0] + r[2] * r[2]) + (r[1] * r[1] + r[3] * r[3]);
  const double norm = std::sqrt(norm2);
  double* q = pose + 3;
  for (int j = 0; j < 4; ++j) q[j] = r[j] / norm;
  double rot[3];
  rotate(q, ref, rot);
  for (int j = 0; j < 3; ++j) pose[j] = c.ca[j] + s * c.dc[j] - rot[j];
}

// planner.motion.bisection_order(n): n first, then coarse-to-fine midpoints
void bisection_order(int n, std::vector<int>* order) {
  order->clear();
  order->push_back(n);
  std::vector<char> seen(static_cast<size_t>(n) + 1, 0);
  seen[0] = seen[static_cast<size_t>(n)] = 1;
  std::vector<std::pair<int, int>> queue{{0, n}}, next;
  while (!queue.empty()) {
    next.clear();
    for (const auto& [lo, hi] : queue) {
      if (hi - lo < 2) continue;
      const int mid = (lo + hi) / 2;
      if (!seen[static_cast<size_t>(mid)]) {
        seen[static_cast<size_t>(mid)] = 1;
        order->push_back(mid);
      }
      next.emplace_back(lo, mid);
      next.emplace_back(mid, hi);
    }
    queue.swap(next);
  }
}

// -- the check of one pose (CollisionWorld.is_free's verdict) ------------------------

Status check_pose(World& w, const double* p) {
  for (int j = 0; j < 7; ++j)
    if (!std::isfinite(p[j])) return kUndecided;
  const double qw = p[3], qx = p[4], qy = p[5], qz = p[6];
  // _clear_of_bench's bound, then the hull (in Python) only when it cannot decide
  if (!(bench_lb(p, w.ref, w.radius_pad, w.bench_z) > 0.0)) return kUndecided;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  const double smallest =
      std::min(std::min(std::fabs(qw), std::fabs(qx)), std::min(std::fabs(qy), std::fabs(qz)));
  if (smallest >= kNoSubnormal) {  // is_free: FCL's quaternion conversion
    tf.linear() = Eigen::Quaterniond(qw, qx, qy, qz).toRotationMatrix();
  } else {  // is_free: rotation_rows' matrix (a zero or tiny component)
    double r[9];
    rotation_rows(p + 3, r);
    tf.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r);
  }
  tf.translation() = fcl::Vector3d(p[0], p[1], p[2]);
  w.moving->setTransform(tf);
  for (size_t i = 0; i < w.order.size(); ++i) {
    const size_t o = w.order[i];
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    ++w.collide_calls;
    if (fcl::collide(w.moving.get(), w.obstacles[o].get(), request, result) > 0) {
      if (i != 0) {
        w.order.erase(w.order.begin() + static_cast<std::ptrdiff_t>(i));
        w.order.insert(w.order.begin(), o);
      }
      return kBlocked;
    }
  }
  return kFree;
}

// -- module functions -------------------------------------------------------------------

// world_new(moving_vertices, moving_faces, reference_point, radius_pad, bench_z) -> world
PyObject* world_new(PyObject*, PyObject* args) {
  PyObject *verts, *faces, *ref_obj;
  double radius_pad, bench_z;
  if (!PyArg_ParseTuple(args, "OOOdd", &verts, &faces, &ref_obj, &radius_pad, &bench_z))
    return nullptr;
  auto world = std::make_unique<World>();
  if (!read_doubles(ref_obj, world->ref, 3)) return nullptr;
  world->radius_pad = radius_pad;
  world->bench_z = bench_z;
  world->moving_geom = build_model(verts, faces);
  if (!world->moving_geom) return nullptr;
  world->moving = std::make_unique<fcl::CollisionObjectd>(world->moving_geom);
  PyObject* capsule = PyCapsule_New(world.get(), kCapsule, free_world);
  if (capsule != nullptr) world.release();
  return capsule;
}

// add_obstacle(world, vertices, faces): a static body in world coordinates
PyObject* add_obstacle(PyObject*, PyObject* args) {
  PyObject *capsule, *verts, *faces;
  if (!PyArg_ParseTuple(args, "OOO", &capsule, &verts, &faces)) return nullptr;
  World* w = world_of(capsule);
  if (w == nullptr) return nullptr;
  auto model = build_model(verts, faces);
  if (!model) return nullptr;
  w->obstacle_geoms.push_back(model);
  w->obstacles.push_back(std::make_unique<fcl::CollisionObjectd>(model));
  w->order.push_back(w->obstacles.size() - 1);
  Py_RETURN_NONE;
}

// pose_status(world, pose) -> (status, collide calls): 0 free, 1 blocked, 2 undecided
// (ask Python)
PyObject* pose_status(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 2) {
    PyErr_SetString(PyExc_TypeError, "pose_status(world, pose)");
    return nullptr;
  }
  World* w = world_of(args[0]);
  double p[7];
  if (w == nullptr || !read_doubles(args[1], p, 7)) return nullptr;
  const long long before = w->collide_calls;
  const Status st = check_pose(*w, p);
  return Py_BuildValue("(iL)", static_cast<int>(st), w->collide_calls - before);
}

// motion_status(world, a, b, ca, cb, n, position)
//   -> (status, position, checked, collide calls, pose|None)
//
// Checks the poses of a -> b at n steps from ``position`` of the sequence [b, then the
// samples k = bisection_order(n)[1:]]: status 0 all free, 1 blocked (at position),
// 2 undecided at position (its pose given: Python checks it, then calls again from
// position + 1). ``checked``: poses checked by this call (the undecided one included);
// collide calls: FCL calls made by it.
// ca/cb: the ends' world reference points, or None.
PyObject* motion_status(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 7) {
    PyErr_SetString(PyExc_TypeError, "motion_status(world, a, b, ca, cb, n, position)");
    return nullptr;
  }
  World* w = world_of(args[0]);
  if (w == nullptr) return nullptr;
  double a[7], b[7], ca[3], cb[3];
  if (!read_doubles(args[1], a, 7) || !read_doubles(args[2], b, 7)) return nullptr;
  const long n = PyLong_AsLong(args[5]);
  const long start = PyLong_AsLong(args[6]);
  if (PyErr_Occurred()) return nullptr;
  if (n < 1 || n > (1L << 24) || start < 0) {
    PyErr_SetString(PyExc_ValueError, "motion_status: n must be in 1..2^24, position >= 0");
    return nullptr;
  }
  long checked = 0;
  long pos = start;
  const long long before = w->collide_calls;
  double pose[7];
  if (pos == 0) {
    ++checked;
    const Status st = check_pose(*w, b);
    if (st != kFree) {
      PyObject* pt = st == kUndecided ? pose_tuple(b) : (Py_INCREF(Py_None), Py_None);
      return Py_BuildValue("(illLN)", static_cast<int>(st), pos, checked, w->collide_calls - before, pt);
    }
    pos = 1;
  }
  if (n > 1) {
    if (!read_centre(args[3], a, w->ref, ca) || !read_centre(args[4], b, w->ref, cb))
      return nullptr;
    Motion m;
    m.n = static_cast<int>(n);
    setup_slerp(a, b, ca, cb, &m.k);
    std::vector<int> order;
    bisection_order(static_cast<int>(n), &order);
    for (; pos < static_cast<long>(order.size()); ++pos) {
      sample(m, order[static_cast<size_t>(pos)], w->ref, pose);
      ++checked;
      const Status st = check_pose(*w, pose);
      if (st == kFree) continue;
      PyObject* pt = st == kUndecided ? pose_tuple(pose) : (Py_INCREF(Py_None), Py_None);
      return Py_BuildValue("(illLN)", static_cast<int>(st), pos, checked, w->collide_calls - before, pt);
    }
  }
  Py_INCREF(Py_None);
  return Py_BuildValue("(illLN)", static_cast<int>(kFree), pos, checked, w->collide_calls - before, Py_None);
}

// samples(a, b, ca, cb, n, reference_point) -> tuple of the n - 1 poses at k = 1 .. n - 1
// (for the loader's self-check against geometry.pose.MotionSamples)
PyObject* samples(PyObject*, PyObject* args) {
  PyObject *a_obj, *b_obj, *ca_obj, *cb_obj, *ref_obj;
  int n;
  if (!PyArg_ParseTuple(args, "OOOOiO", &a_obj, &b_obj, &ca_obj, &cb_obj, &n, &ref_obj))
    return nullptr;
  double a[7], b[7], ca[3], cb[3], ref[3], pose[7];
  if (!read_doubles(a_obj, a, 7) || !read_doubles(b_obj, b, 7) || !read_doubles(ref_obj, ref, 3))
    return nullptr;
  if (!read_centre(ca_obj, a, ref, ca) || !read_centre(cb_obj, b, ref, cb)) return nullptr;
  if (n < 1 || n > (1 << 20)) {
    PyErr_SetString(PyExc_ValueError, "samples: n must be in 1..2^20");
    return nullptr;
  }
  Motion m;
  m.n = n;
  setup_slerp(a, b, ca, cb, &m.k);
  PyObject* out = PyTuple_New(n - 1);
  if (out == nullptr) return nullptr;
  for (int k = 1; k < n; ++k) {
    sample(m, k, ref, pose);
    PyObject* pt = pose_tuple(pose);
    if (pt == nullptr) {
      Py_DECREF(out);
      return nullptr;
    }
    PyTuple_SET_ITEM(out, k - 1, pt);
  }
  return out;
}

// order(n) -> bisection_order(n) (for the tests)
PyObject* order(PyObject*, PyObject* arg) {
  const long n = PyLong_AsLong(arg);
  if (PyErr_Occurred()) return nullptr;
  if (n < 1 || n > (1L << 20)) {
    PyErr_SetString(PyExc_ValueError, "order: n must be in 1..2^20");
    return nullptr;
  }
  std::vector<int> o;
  bisection_order(static_cast<int>(n), &o);
  PyObject* out = PyTuple_New(static_cast<Py_ssize_t>(o.size()));
  if (out == nullptr) return nullptr;
  for (size_t i = 0; i < o.size(); ++i)
    PyTuple_SET_ITEM(out, static_cast<Py_ssize_t>(i), PyLong_FromLong(o[i]));
  return out;
}

PyMethodDef kMethods[] = {
    {"world_new", world_new, METH_VARARGS, "world_new(verts, faces, ref, radius_pad, bench_z)"},
    {"add_obstacle", add_obstacle, METH_VARARGS, "add_obstacle(world, verts, faces)"},
    {"pose_status", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(pose_status)),
     METH_FASTCALL, "pose_status(world, pose) -> 0 free, 1 blocked, 2 undecided"},
    {"motion_status", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(motion_status)),
     METH_FASTCALL, "motion_status(world, a, b, ca, cb, n, position)"},
    {"samples", samples, METH_VARARGS, "samples(a, b, ca, cb, n, ref)"},
    {"order", order, METH_O, "order(n): bisection order"},
    {nullptr, nullptr, 0, nullptr},
};

PyModuleDef kModule = {PyModuleDef_HEAD_INIT, "_motion_check",
                       "Discrete motion checks in native code (see motion_check.cpp).", -1,
                       kMethods};

}  // namespace

PyMODINIT_FUNC PyInit__motion_check(void) { return PyModule_Create(&kModule); }
