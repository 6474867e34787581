// Shared by the native modules (motion_check.cpp, margin_sweep.cpp): argument reading
// and geometry/pose.py's pose arithmetic, operation for operation (no fused
// multiply-adds: built with -ffp-contract=off).
#pragma once

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace native_common {

inline bool read_doubles(PyObject* obj, double* out, Py_ssize_t n) {
  Py_buffer view;
  if (PyObject_GetBuffer(obj, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) == 0) {
    const bool doubles = view.itemsize == 8 && view.format != nullptr &&
                         (std::strcmp(view.format, "d") == 0 || std::strcmp(view.format, "<d") == 0 ||
                          std::strcmp(view.format, "=d") == 0);
    const bool ok = doubles && view.ndim == 1 && view.len == n * 8;
    if (ok) std::memcpy(out, view.buf, static_cast<size_t>(n) * 8);
    PyBuffer_Release(&view);
    if (ok) return true;
    if (doubles) {  // float64 of another shape: refused, as pose_array refuses it
      PyErr_Format(PyExc_ValueError, "expected %zd floats in one dimension", n);
      return false;
    }
  } else {
    PyErr_Clear();
  }
  PyObject* seq = PySequence_Fast(obj, "expected a sequence of floats");
  if (seq == nullptr) return false;
  if (PySequence_Fast_GET_SIZE(seq) != n) {
    Py_DECREF(seq);
    PyErr_Format(PyExc_ValueError, "expected %zd floats", n);
    return false;
  }
  PyObject** items = PySequence_Fast_ITEMS(seq);
  for (Py_ssize_t i = 0; i < n; ++i) {
    out[i] = PyFloat_AsDouble(items[i]);
    if (out[i] == -1.0 && PyErr_Occurred()) {
      Py_DECREF(seq);
      return false;
    }
  }
  Py_DECREF(seq);
  return true;
}

// A contiguous (rows, 3) buffer of format fmt ("d" or "i"); rows out.
inline bool get_table(PyObject* obj, Py_buffer* view, char fmt, Py_ssize_t* rows) {
  if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_ND) != 0)
    return false;
  const Py_ssize_t item = fmt == 'd' ? 8 : 4;
  const char* f = view->format;
  const bool fmt_ok = f != nullptr && (f[0] == fmt || ((f[0] == '<' || f[0] == '=') && f[1] == fmt));
  if (!fmt_ok || view->itemsize != item || view->ndim != 2 || view->shape[1] != 3) {
    PyBuffer_Release(view);
    PyErr_Format(PyExc_ValueError, "expected a contiguous (N, 3) array of %s",
                 fmt == 'd' ? "float64" : "int32");
    return false;
  }
  *rows = view->shape[0];
  return true;
}

// A mesh's (N, 3) float64 vertices and (M, 3) int32 faces as buffers (released on
// destruction); ``ok`` false with a Python error set when either is malformed or a face
// names a vertex outside the mesh.
class MeshBuffers {
 public:
  MeshBuffers(PyObject* verts, PyObject* faces) {
    if (!get_table(verts, &vv_, 'd', &nv)) return;
    has_v_ = true;
    if (!get_table(faces, &fv_, 'i', &nf)) return;
    has_f_ = true;
    v = static_cast<const double*>(vv_.buf);
    f = static_cast<const int*>(fv_.buf);
    for (Py_ssize_t i = 0; i < 3 * nf; ++i) {
      if (f[i] < 0 || f[i] >= nv) {
        PyErr_SetString(PyExc_ValueError, "a face names a vertex outside the mesh");
        return;
      }
    }
    ok = true;
  }
  ~MeshBuffers() {
    if (has_v_) PyBuffer_Release(&vv_);
    if (has_f_) PyBuffer_Release(&fv_);
  }
  MeshBuffers(const MeshBuffers&) = delete;
  MeshBuffers& operator=(const MeshBuffers&) = delete;

  const double* v = nullptr;
  const int* f = nullptr;
  Py_ssize_t nv = 0, nf = 0;
  bool ok = false;

 private:
  Py_buffer vv_{}, fv_{};
  bool has_v_ = false, has_f_ = false;
};

// -- pose arithmetic (geometry/pose.py's, operation for operation) --------------------

inline void rotate(const double* q, const double* v, double* out) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double vx = v[0], vy = v[1], vz = v[2];
  const double tx = 2.0 * (y * vz - z * vy);
  const double ty = 2.0 * (z * vx - x * vz);
  const double tz = 2.0 * (x * vy - y * vx);
  out[0] = vx + w * tx + (y * tz - z * ty);
  out[1] = vy + w * ty + (z * tx - x * tz);
  out[2] = vz + w * tz + (x * ty - y * tx);
}

// reference_point_world for one pose
inline void centre_of(const double* pose, const double* ref, double* c) {
  double r[3];
  rotate(pose + 3, ref, r);
  for (int j = 0; j < 3; ++j) c[j] = pose[j] + r[j];
}

inline PyObject* pose_tuple(const double* p) {
  return Py_BuildValue("(ddddddd)", p[0], p[1], p[2], p[3], p[4], p[5], p[6]);
}

inline bool read_centre(PyObject* obj, const double* pose, const double* ref, double* c) {
  if (obj == Py_None) {
    centre_of(pose, ref, c);
    return true;
  }
  return read_doubles(obj, c, 3);
}

// geometry.pose.rotation_z_row: the last row of a unit quaternion's (w, x, y, z) matrix
inline void rotation_z_row(const double* q, double* row) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  row[0] = 2 * (x * z - w * y);
  row[1] = 2 * (y * z + w * x);
  row[2] = 1 - 2 * (x * x + y * y);
}

// geometry.pose.rotation_rows: the whole matrix, row-major
inline void rotation_rows(const double* q, double* m) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  m[0] = 1 - 2 * (y * y + z * z);
  m[1] = 2 * (x * y - w * z);
  m[2] = 2 * (x * z + w * y);
  m[3] = 2 * (x * y + w * z);
  m[4] = 1 - 2 * (x * x + z * z);
  m[5] = 2 * (y * z - w * x);
  rotation_z_row(q, m + 6);
}

// CollisionWorld.bench_distance_lb (the 3-term dot summed in order: the loader checks it)
inline double bench_lb(const double* p, const double* ref, double radius_pad, double bench_z) {
  double row[3];
  rotation_z_row(p + 3, row);
  return p[2] + (row[0] * ref[0] + row[1] * ref[1] + row[2] * ref[2]) - radius_pad - bench_z;
}

// A motion's slerp constants (geometry/pose.py: _slerp_constants, MotionSamples): the
// orientations on the shorter arc, the linear branch's difference or the angle and its
// sine, the reference point's start and displacement. The 4-term dot is numpy's 1-D dot,
// summed in order (the loader checks it).
struct Slerp {
  double qa[4], qb[4], diff[4], ca[3], dc[3];
  double theta = 0.0, sin_t = 0.0;
  bool linear = false;
};

inline void setup_slerp(const double* a, const double* b, const double* ca, const double* cb,
                        Slerp* m) {
  for (int j = 0; j < 4; ++j) {
    m->qa[j] = a[3 + j];
    m->qb[j] = b[3 + j];
  }
  for (int j = 0; j < 3; ++j) {
    m->ca[j] = ca[j];
    m->dc[j] = cb[j] - ca[j];
  }
  double dot = m->qa[0] * m->qb[0] + m->qa[1] * m->qb[1] + m->qa[2] * m->qb[2] + m->qa[3] * m->qb[3];
  if (dot < 0.0) {
    for (double& v : m->qb) v = -v;
    dot = -dot;
  }
  m->linear = dot > 1.0 - 1e-12;
  if (m->linear) {
    for (int j = 0; j < 4; ++j) m->diff[j] = m->qb[j] - m->qa[j];
  } else {
    m->theta = std::acos(std::min(dot, 1.0));
    m->sin_t = std::sin(m->theta);
  }
}

}  // namespace native_common
