// _margin_sweep: the certificate's margin sweep of a straight motion in native code
// (Python 3 extension; geometry/collision/certificate.py _margin_sweep, step for step).
//
// The threshold tests are CoalBackend.clear_by's: coal security-margin collisions against
// coal OBBRSS models of the same meshes, built with the same calls, through the very
// libcoal the coal wheel installed. The poses are MotionInterpolator's bits (the loader
// checks them: geometry/collision/native.py). A call runs the sweep from a state (reach,
// delta) until the motion is certified, a test fails (Python then checks that pose, its
// floor and its budget, and calls again) or a pose comes near the bench, whose hull test
// stays in Python (that query is left uncounted: Python sweeps on from the same state).
//
// A module of its own: libcoal and Debian's libfcl (motion_check.cpp) link two octomap
// versions, which must not share one module's symbol scope.
//
// Built by geometry/collision/native_build.py (make native).

#include "common.hpp"

#include <algorithm>
#include <memory>
#include <vector>

#include <coal/BV/OBBRSS.h>
#include <coal/BVH/BVH_model.h>
#include <coal/collision.h>

namespace {

using namespace native_common;
using CoalModel = coal::BVHModel<coal::OBBRSS>;
constexpr const char* kCapsule = "margin_sweep.World";

struct World {
  std::vector<std::shared_ptr<CoalModel>> models;  // [moving, obstacles...]
  std::vector<std::unique_ptr<coal::ComputeCollision>> pairs;
  double ref[3] = {0.0, 0.0, 0.0};
  double radius_pad = 0.0;
  double bench_z = 0.0;
};

World* world_of(PyObject* capsule) {
  return static_cast<World*>(PyCapsule_GetPointer(capsule, kCapsule));
}

void free_world(PyObject* capsule) { delete world_of(capsule); }

// MotionInterpolator's constants: its ends and their slerp
struct Line {
  double a[7], b[7];
  Slerp k;
};

void setup_line(const double* a, const double* b, const double* ca, const double* cb, Line* l) {
  std::memcpy(l->a, a, sizeof l->a);
  std::memcpy(l->b, b, sizeof l->b);
  setup_slerp(a, b, ca, cb, &l->k);
}

// StraightMotion.pose(s): the ends exactly at s <= 0 and s >= 1
void line_pose(const Line& l, double s, const double* ref, double* pose) {
  if (s <= 0.0) {
    std::memcpy(pose, l.a, sizeof l.a);
    return;
  }
  if (s >= 1.0) {
    std::memcpy(pose, l.b, sizeof l.b);
    return;
  }
  // MotionInterpolator.floats (the norm's dot by numpy, summed in order)
  const Slerp& k = l.k;
  double out[4];
  if (k.linear) {
    for (int j = 0; j < 4; ++j) out[j] = k.qa[j] + s * k.diff[j];
  } else {
    const double u = std::sin((1.0 - s) * k.theta) / k.sin_t;
    const double v = std::sin(s * k.theta) / k.sin_t;
    for (int j = 0; j < 4; ++j) out[j] = u * k.qa[j] + v * k.qb[j];
  }
  const double n = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
  double* q = pose + 3;
  for (int j = 0; j < 4; ++j) q[j] = out[j] / n;
  double c[3], r[3];
  for (int j = 0; j < 3; ++j) c[j] = k.ca[j] + s * k.dc[j];
  rotate(q, ref, r);
  for (int j = 0; j < 3; ++j) pose[j] = c[j] - r[j];
}

// CoalBackend.clear_by at a pose: 1 clear (lb out), 0 not, -1 the bench needs the hull
int clear_by(const World& w, const double* pose, double d, double* lb_out) {
  double lb = bench_lb(pose, w.ref, w.radius_pad, w.bench_z);
  if (lb < d) return -1;
  double r[9];  // CoalBackend._place: rotation_rows' matrix
  rotation_rows(pose + 3, r);
  coal::Transform3s tf;
  tf.setRotation(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r));
  tf.setTranslation(coal::Vec3s(pose[0], pose[1], pose[2]));
  const coal::Transform3s identity;
  coal::CollisionRequest request;
  request.security_margin = d;
  for (const auto& pair : w.pairs) {
    coal::CollisionResult result;
    if ((*pair)(tf, identity, request, result)) {
      *lb_out = 0.0;
      return 0;
    }
    lb = std::min(lb, result.distance_lower_bound);
  }
  *lb_out = std::max(lb, d);
  return 1;
}

std::shared_ptr<CoalModel> build_coal_model(PyObject* verts_obj, PyObject* faces_obj) {
  const MeshBuffers mesh(verts_obj, faces_obj);
  if (!mesh.ok) return nullptr;
  coal::MatrixX3s points(mesh.nv, 3);
  coal::Matrixx3i tris(mesh.nf, 3);
  for (Py_ssize_t i = 0; i < mesh.nv; ++i)
    for (int j = 0; j < 3; ++j) points(i, j) = mesh.v[3 * i + j];
  for (Py_ssize_t i = 0; i < mesh.nf; ++i)
    for (int j = 0; j < 3; ++j) tris(i, j) = mesh.f[3 * i + j];
  // backends._coal_bvh: beginModel(faces, vertices), addVertices, addTriangles, endModel
  auto model = std::make_shared<CoalModel>();
  model->beginModel(static_cast<unsigned>(mesh.nf), static_cast<unsigned>(mesh.nv));
  model->addVertices(points);
  model->addTriangles(tris);
  model->endModel();
  return model;
}

// world_new(moving_vertices, moving_faces, [(vertices, faces), ...], reference_point,
//           radius_pad, bench_z) -> world
PyObject* world_new(PyObject*, PyObject* args) {
  PyObject *verts, *faces, *obstacles, *ref_obj;
  double radius_pad, bench_z;
  if (!PyArg_ParseTuple(args, "OOOOdd", &verts, &faces, &obstacles, &ref_obj, &radius_pad,
                        &bench_z))
    return nullptr;
  auto world = std::make_unique<World>();
  if (!read_doubles(ref_obj, world->ref, 3)) return nullptr;
  world->radius_pad = radius_pad;
  world->bench_z = bench_z;
  auto moving = build_coal_model(verts, faces);
  if (!moving) return nullptr;
  world->models.push_back(moving);
  PyObject* seq = PySequence_Fast(obstacles, "world_new: obstacles must be a sequence");
  if (seq == nullptr) return nullptr;
  for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(seq); ++i) {
    PyObject *ov, *of;
    if (!PyArg_ParseTuple(PySequence_Fast_GET_ITEM(seq, i), "OO", &ov, &of)) {
      Py_DECREF(seq);
      return nullptr;
    }
    auto model = build_coal_model(ov, of);
    if (!model) {
      Py_DECREF(seq);
      return nullptr;
    }
    world->models.push_back(model);
  }
  Py_DECREF(seq);
  for (size_t i = 1; i < world->models.size(); ++i)
    world->pairs.push_back(std::make_unique<coal::ComputeCollision>(world->models[0].get(),
                                                                    world->models[i].get()));
  PyObject* capsule = PyCapsule_New(world.get(), kCapsule, free_world);
  if (capsule != nullptr) world.release();
  return capsule;
}

// sweep(world, (a, b, ca, cb), (bound, margin, slack),
//       (safety, grow, shrink, max_delta, max_passes), (reach, delta, min_clearance))
//   -> (code, c, reach, delta, queries, min_clearance, pose | None)
// code 0: certified (reach >= 1); 1: the test at c failed (delta already shrunk; its pose
// given); 2: the pose at c is near the bench (not counted: Python goes on from reach, delta);
// 3: max_passes tests passed (Python looks at its deadline and calls again from the state)
PyObject* sweep(PyObject*, PyObject* args) {
  PyObject *capsule, *a_obj, *b_obj, *ca_obj, *cb_obj;
  double bound, margin, slack, safety, grow, shrink, max_delta, reach, delta, min_clearance;
  long long max_passes;
  if (!PyArg_ParseTuple(args, "O(OOOO)(ddd)(ddddL)(ddd)", &capsule, &a_obj, &b_obj, &ca_obj,
                        &cb_obj, &bound, &margin, &slack, &safety, &grow, &shrink, &max_delta,
                        &max_passes, &reach, &delta, &min_clearance))
    return nullptr;
  World* w = world_of(capsule);
  if (w == nullptr) return nullptr;
  if (!(bound > 0.0)) {
    PyErr_SetString(PyExc_ValueError, "sweep: the bound must be positive");
    return nullptr;
  }
  if (max_passes < 1) {
    PyErr_SetString(PyExc_ValueError, "sweep: max_passes must be at least 1");
    return nullptr;
  }
  double a[7], b[7], ca[3], cb[3], pose[7];
  if (!read_doubles(a_obj, a, 7) || !read_doubles(b_obj, b, 7) || !read_doubles(ca_obj, ca, 3) ||
      !read_doubles(cb_obj, cb, 3))
    return nullptr;
  Line line;
  setup_line(a, b, ca, cb, &line);
  long long queries = 0, passes = 0;
  while (reach < 1.0) {
    if (passes == max_passes) {
      Py_INCREF(Py_None);
      return Py_BuildValue("(idddLdN)", 3, reach, reach, delta, queries, min_clearance, Py_None);
    }
    const double c = std::min(reach + (delta - slack) / bound * safety, 1.0);
    line_pose(line, c, w->ref, pose);
    double lb = 0.0;
    const int ok = clear_by(*w, pose, margin + delta, &lb);
    if (ok < 0) {
      Py_INCREF(Py_None);
      return Py_BuildValue("(idddLdN)", 2, c, reach, delta, queries, min_clearance, Py_None);
    }
    ++queries;
    if (ok == 1) {
      lb = std::max(lb, margin + delta) - slack;
      min_clearance = std::min(min_clearance, lb);
      reach = c + (lb - margin) / bound * safety;
      delta = std::min(delta * grow, max_delta);
      ++passes;
      continue;
    }
    delta /= shrink;
    return Py_BuildValue("(idddLdN)", 1, c, reach, delta, queries, min_clearance,
                         pose_tuple(pose));
  }
  Py_INCREF(Py_None);
  return Py_BuildValue("(idddLdN)", 0, 1.0, reach, delta, queries, min_clearance, Py_None);
}

// line_pose(a, b, ca, cb, reference_point, s) -> the pose (MotionInterpolator's bits)
PyObject* line_pose_of(PyObject*, PyObject* args) {
  PyObject *a_obj, *b_obj, *ca_obj, *cb_obj, *ref_obj;
  double s;
  if (!PyArg_ParseTuple(args, "OOOOOd", &a_obj, &b_obj, &ca_obj, &cb_obj, &ref_obj, &s))
    return nullptr;
  double a[7], b[7], ca[3], cb[3], ref[3], pose[7];
  if (!read_doubles(a_obj, a, 7) || !read_doubles(b_obj, b, 7) || !read_doubles(ca_obj, ca, 3) ||
      !read_doubles(cb_obj, cb, 3) || !read_doubles(ref_obj, ref, 3))
    return nullptr;
  Line line;
  setup_line(a, b, ca, cb, &line);
  line_pose(line, s, ref, pose);
  return pose_tuple(pose);
}

// bench_lb(pose, reference_point, radius_pad, bench_z) -> bench_distance_lb's value
PyObject* bench_lb_of(PyObject*, PyObject* args) {
  PyObject *pose_obj, *ref_obj;
  double pad, bench_z, pose[7], ref[3];
  if (!PyArg_ParseTuple(args, "OOdd", &pose_obj, &ref_obj, &pad, &bench_z)) return nullptr;
  if (!read_doubles(pose_obj, pose, 7) || !read_doubles(ref_obj, ref, 3)) return nullptr;
  return PyFloat_FromDouble(bench_lb(pose, ref, pad, bench_z));
}

PyMethodDef kMethods[] = {
    {"world_new", world_new, METH_VARARGS,
     "world_new(verts, faces, obstacles, ref, radius_pad, bench_z)"},
    {"sweep", sweep, METH_VARARGS, "sweep(world, ends, motion, constants, state)"},
    {"line_pose", line_pose_of, METH_VARARGS, "line_pose(a, b, ca, cb, ref, s)"},
    {"bench_lb", bench_lb_of, METH_VARARGS, "bench_lb(pose, ref, radius_pad, bench_z)"},
    {nullptr, nullptr, 0, nullptr},
};

PyModuleDef kModule = {PyModuleDef_HEAD_INIT, "_margin_sweep",
                       "The certificate's margin sweep in native code (see margin_sweep.cpp).",
                       -1, kMethods};

}  // namespace

PyMODINIT_FUNC PyInit__margin_sweep(void) { return PyModule_Create(&kModule); }
