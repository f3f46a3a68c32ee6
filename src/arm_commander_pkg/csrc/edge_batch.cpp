// Batched state checks of the coal backend: the states of a motion checked in one call.
//
// Python (arm_commander.planning.collision.edge_batch) hands over the reduced robot model (the
// one-dof joints' placements and axes), the primitive collision geometry of the robot and the
// world (boxes, cylinders, spheres, capsules, half spaces) with their placements, and the checked
// pairs with their security margins; first_collision() then does, per state, the forward
// kinematics, the placement of every geometry, cheap tests that a pair is farther apart than its
// margin (bounding spheres, oriented bounding boxes, axis segments: then it cannot collide) and
// coal's narrow phase on the remaining
// pairs only, with the same requests as the Python
// check (contact enabled, one contact, the pair's security margin). One C call per motion
// instead of one Python call, a broad phase and a bounding-box update per state.
#include <coal/collision.h>
#include <coal/shape/geometric_shapes.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace {

using coal::Matrix3s;
using coal::Vec3s;

struct Joint {
  int parent;
  int type;  // 0 none (the universe), 1 revolute, 2 prismatic
  int iq;
  Vec3s axis;
  Matrix3s R;
  Vec3s t;
};

// The lower bound sees each primitive as a core swept by a radius: a sphere is a point, a
// cylinder or capsule the segment of its axis (a cylinder lies within its capsule), a box its
// oriented box (radius 0); a half space has no bound (always checked).
enum Core { POINT, SEGMENT, BOX, UNBOUNDED };

struct Geometry {
  int joint;
  std::shared_ptr<coal::CollisionGeometry> shape;
  Matrix3s R;
  Vec3s t;
  Core core;
  double half;     // half length of the segment (along the local z axis, coal's)
  Vec3s halfside;  // of the box
  double radius;   // about the core
  double sphere;   // radius of a sphere about the placement's origin containing the shape
  Vec3s box;       // half sides of an oriented box about the placement containing the shape
};

struct Pair {
  int a;
  int b;
  double margin;
  double reach;  // sphere_a + sphere_b + margin: centres farther apart cannot collide
  coal::CollisionRequest request;
  // Keeps its GJK solver (building one is the cost of coal::collide); made on the pair's first
  // narrow-phase call: most pairs never get there, and a scene is rebuilt on every change.
  std::shared_ptr<coal::ComputeCollision> narrow;
  long calls = 0;  // narrow-phase calls of this pair
};

struct Batch {
  int nq = 0;
  std::vector<Joint> joints;
  std::vector<Geometry> geometries;
  std::vector<Pair> pairs;
  std::vector<Matrix3s> oR;
  std::vector<Vec3s> ot;
  std::vector<coal::Transform3s> placed;
  long narrow = 0;  // narrow-phase calls made, for the benchmark's counters
};

void read_pose(const double* p, Matrix3s& R, Vec3s& t) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = p[3 * r + c];
  t = Vec3s(p[9], p[10], p[11]);
}

bool make_shape(int type, const double* p, Geometry& G) {
  G.half = 0.0;
  G.halfside = Vec3s::Zero();
  G.radius = 0.0;
  switch (type) {
    case 0:
      G.core = BOX;
      G.halfside = 0.5 * Vec3s(p[0], p[1], p[2]);
      G.shape = std::make_shared<coal::Box>(p[0], p[1], p[2]);
      return true;
    case 1:
    case 3:
      G.core = SEGMENT;
      G.half = 0.5 * p[1];
      G.radius = p[0];
      if (type == 1)
        G.shape = std::make_shared<coal::Cylinder>(p[0], p[1]);
      else
        G.shape = std::make_shared<coal::Capsule>(p[0], p[1]);
      return true;
    case 2:
      G.core = POINT;
      G.radius = p[0];
      G.shape = std::make_shared<coal::Sphere>(p[0]);
      return true;
    case 4:
      G.core = UNBOUNDED;
      G.shape = std::make_shared<coal::Halfspace>(Vec3s(p[0], p[1], p[2]), p[3]);
      return true;
    default:
      return false;
  }
}

// Distance from point p to the box of half sides h placed at (R, t).
double point_box(const Vec3s& p, const Matrix3s& R, const Vec3s& t, const Vec3s& h) {
  const Vec3s local = (R.transpose() * (p - t)).cwiseAbs() - h;
  return local.cwiseMax(0.0).norm();
}

// Distance between the segments p1-q1 and p2-q2 (Ericson, Real-Time Collision Detection, 5.1.9).
double segment_segment(const Vec3s& p1, const Vec3s& q1, const Vec3s& p2, const Vec3s& q2) {
  const Vec3s d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double eps = 1e-12;
  double s = 0.0, u = 0.0;
  if (a <= eps && e <= eps) return r.norm();
  if (a <= eps) {
    u = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= eps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > eps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      u = (b * s + f) / e;
      if (u < 0.0) {
        u = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (u > 1.0) {
        u = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p1 + d1 * s) - (p2 + d2 * u)).norm();
}

// Whether the oriented boxes (centre c, rotation R, half sides e) are apart by the separating
// axis test (Ericson, Real-Time Collision Detection, 4.4.1); the epsilon makes it conservative.
bool boxes_apart(const Vec3s& ca, const Matrix3s& Ra, const Vec3s& e, const Vec3s& cb, const Matrix3s& Rb,
                 const Vec3s& f) {
  const Matrix3s R = Ra.transpose() * Rb;
  const Vec3s t = Ra.transpose() * (cb - ca);
  const Matrix3s A = (R.cwiseAbs().array() + 1e-9).matrix();
  for (int i = 0; i < 3; ++i)
    if (std::abs(t[i]) > e[i] + f.dot(A.row(i))) return true;
  for (int j = 0; j < 3; ++j)
    if (std::abs(t.dot(R.col(j))) > e.dot(A.col(j)) + f[j]) return true;
  if (std::abs(t[2] * R(1, 0) - t[1] * R(2, 0)) > e[1] * A(2, 0) + e[2] * A(1, 0) + f[1] * A(0, 2) + f[2] * A(0, 1))
    return true;
  if (std::abs(t[2] * R(1, 1) - t[1] * R(2, 1)) > e[1] * A(2, 1) + e[2] * A(1, 1) + f[0] * A(0, 2) + f[2] * A(0, 0))
    return true;
  if (std::abs(t[2] * R(1, 2) - t[1] * R(2, 2)) > e[1] * A(2, 2) + e[2] * A(1, 2) + f[0] * A(0, 1) + f[1] * A(0, 0))
    return true;
  if (std::abs(t[0] * R(2, 0) - t[2] * R(0, 0)) > e[0] * A(2, 0) + e[2] * A(0, 0) + f[1] * A(1, 2) + f[2] * A(1, 1))
    return true;
  if (std::abs(t[0] * R(2, 1) - t[2] * R(0, 1)) > e[0] * A(2, 1) + e[2] * A(0, 1) + f[0] * A(1, 2) + f[2] * A(1, 0))
    return true;
  if (std::abs(t[0] * R(2, 2) - t[2] * R(0, 2)) > e[0] * A(2, 2) + e[2] * A(0, 2) + f[0] * A(1, 1) + f[1] * A(1, 0))
    return true;
  if (std::abs(t[1] * R(0, 0) - t[0] * R(1, 0)) > e[0] * A(1, 0) + e[1] * A(0, 0) + f[1] * A(2, 2) + f[2] * A(2, 1))
    return true;
  if (std::abs(t[1] * R(0, 1) - t[0] * R(1, 1)) > e[0] * A(1, 1) + e[1] * A(0, 1) + f[0] * A(2, 2) + f[2] * A(2, 0))
    return true;
  if (std::abs(t[1] * R(0, 2) - t[0] * R(1, 2)) > e[0] * A(1, 2) + e[1] * A(0, 2) + f[0] * A(2, 1) + f[1] * A(2, 0))
    return true;
  return false;
}

// Whether the pair is provably farther apart than its margin: bounding spheres, then the
// pieces' oriented bounding boxes (one grown by the margin), then, for two segment / point cores,
// the distance of the cores.
bool apart(const Geometry& A, const coal::Transform3s& TA, const Geometry& B, const coal::Transform3s& TB,
           double margin, double reach) {
  const Vec3s& ca = TA.getTranslation();
  const Vec3s& cb = TB.getTranslation();
  if ((ca - cb).squaredNorm() > reach * reach) return true;  // reach inf (a half space): never
  if (A.core == UNBOUNDED || B.core == UNBOUNDED) return false;
  if (boxes_apart(ca, TA.getRotation(), A.box.array() + margin, cb, TB.getRotation(), B.box)) return true;
  if (A.core == BOX || B.core == BOX) return false;
  const Vec3s za = TA.getRotation().col(2) * A.half, zb = TB.getRotation().col(2) * B.half;
  return segment_segment(ca - za, ca + za, cb - zb, cb + zb) - A.radius - B.radius > margin;
}

void place(Batch& b, const double* q) {
  for (size_t j = 1; j < b.joints.size(); ++j) {
    const Joint& J = b.joints[j];
    const Matrix3s& pR = b.oR[J.parent];
    b.ot[j] = pR * J.t + b.ot[J.parent];
    if (J.type == 1) {
      b.oR[j] = pR * J.R * Eigen::AngleAxis<double>(q[J.iq], J.axis).toRotationMatrix();
    } else {
      b.oR[j] = pR * J.R;
      if (J.type == 2) b.ot[j] += b.oR[j] * (J.axis * q[J.iq]);
    }
  }
  for (size_t g = 0; g < b.geometries.size(); ++g) {
    const Geometry& G = b.geometries[g];
    b.placed[g] = coal::Transform3s(b.oR[G.joint] * G.R, b.oR[G.joint] * G.t + b.ot[G.joint]);
  }
}

}  // namespace

extern "C" {

// joint_pose / geometry_pose: 12 doubles each (rotation row-major, then translation).
// joint_type: 0 none, 1 revolute, 2 prismatic; joint 0 is the universe. geometry_type: 0 box
// (x, y, z sides), 1 cylinder (radius, length), 2 sphere (radius), 3 capsule (radius, length),
// 4 half space (normal, offset); 4 parameters each. Returns null on a bad type.
void* eb_create(int nq, int njoints, const int* parent, const int* joint_type, const int* joint_iq,
                const double* joint_axis, const double* joint_pose, int ngeometries, const int* geometry_joint,
                const int* geometry_type, const double* geometry_params, const double* geometry_pose, int npairs,
                const int* pair_a, const int* pair_b, const double* pair_margin) {
  auto* b = new Batch();
  b->nq = nq;
  b->joints.resize(njoints);
  for (int j = 0; j < njoints; ++j) {
    Joint& J = b->joints[j];
    J.parent = parent[j];
    J.type = joint_type[j];
    J.iq = joint_iq[j];
    J.axis = Vec3s(joint_axis[3 * j], joint_axis[3 * j + 1], joint_axis[3 * j + 2]);
    read_pose(joint_pose + 12 * j, J.R, J.t);
    if (j > 0 && (J.parent < 0 || J.parent >= j || J.iq < 0 || J.iq >= nq)) {
      delete b;
      return nullptr;
    }
  }
  b->oR.assign(njoints, Matrix3s::Identity());
  b->ot.assign(njoints, Vec3s::Zero());
  b->geometries.resize(ngeometries);
  for (int g = 0; g < ngeometries; ++g) {
    Geometry& G = b->geometries[g];
    G.joint = geometry_joint[g];
    const bool known = make_shape(geometry_type[g], geometry_params + 4 * g, G);
    read_pose(geometry_pose + 12 * g, G.R, G.t);
    G.sphere = G.core == UNBOUNDED ? std::numeric_limits<double>::infinity()
                                   : G.half + G.radius + G.halfside.norm();
    G.box = G.core == BOX ? G.halfside : Vec3s(G.radius, G.radius, G.radius + G.half);
    if (!known || G.joint < 0 || G.joint >= njoints) {
      delete b;
      return nullptr;
    }
  }
  b->placed.resize(ngeometries);
  b->pairs.resize(npairs);
  for (int k = 0; k < npairs; ++k) {
    Pair& P = b->pairs[k];
    P.a = pair_a[k];
    P.b = pair_b[k];
    if (P.a < 0 || P.a >= ngeometries || P.b < 0 || P.b >= ngeometries) {
      delete b;
      return nullptr;
    }
    P.margin = pair_margin[k] + 1e-9;  // round-off
    P.reach = b->geometries[P.a].sphere + b->geometries[P.b].sphere + P.margin;
    P.request = coal::CollisionRequest(coal::CONTACT, 1);
    P.request.security_margin = pair_margin[k];
    // GJK starts from the pair's last separating direction: consecutive states of a motion are
    // close, so it converges in a few iterations (12 % of the time per state in the benchmark
    // cell); the answer is GJK's either way.
    P.request.gjk_initial_guess = coal::GJKInitialGuess::CachedGuess;
  }
  return b;
}

void eb_destroy(void* handle) { delete static_cast<Batch*>(handle); }

// Index of the first of the n states (row-major n x nq) at which a pair collides, or -1.
int eb_first_collision(void* handle, const double* states, int n) {
  Batch& b = *static_cast<Batch*>(handle);
  for (int k = 0; k < n; ++k) {
    place(b, states + static_cast<long>(k) * b.nq);
    for (Pair& P : b.pairs) {
      const coal::Transform3s& A = b.placed[P.a];
      const coal::Transform3s& B = b.placed[P.b];
      if (apart(b.geometries[P.a], A, b.geometries[P.b], B, P.margin, P.reach)) continue;
      ++b.narrow;
      ++P.calls;
      if (!P.narrow)
        P.narrow = std::make_shared<coal::ComputeCollision>(b.geometries[P.a].shape.get(), b.geometries[P.b].shape.get());
      coal::CollisionResult result;
      (*P.narrow)(A, B, P.request, result);
      P.request.updateGuess(result);
      if (result.isCollision()) return k;
    }
  }
  return -1;
}

// The same for the n states a + (k / n) (b - a), k = 1 .. n (computed as numpy computes them).
int eb_first_collision_on_segment(void* handle, const double* a, const double* b, int n) {
  Batch& B = *static_cast<Batch*>(handle);
  std::vector<double> q(B.nq), delta(B.nq);
  for (int i = 0; i < B.nq; ++i) delta[i] = b[i] - a[i];
  for (int k = 1; k <= n; ++k) {
    const double f = static_cast<double>(k) / static_cast<double>(n);
    for (int i = 0; i < B.nq; ++i) q[i] = a[i] + f * delta[i];
    if (eb_first_collision(handle, q.data(), 1) == 0) return k - 1;
  }
  return -1;
}

long eb_narrow_calls(void* handle) { return static_cast<Batch*>(handle)->narrow; }

// The narrow-phase calls per pair so far, into out[npairs].
void eb_pair_calls(void* handle, long* out) {
  const Batch& b = *static_cast<Batch*>(handle);
  for (size_t k = 0; k < b.pairs.size(); ++k) out[k] = b.pairs[k].calls;
}

}  // extern "C"
