// The C++ harness of spherize: meshes are read with OpenMesh, passed to the C
// API as flat arrays, and every result is checked with CGAL (exact predicates,
// self-intersection, Hausdorff distance) - tools nobody on this project wrote.
//
// One translation unit on purpose: CGAL is header-only and slow to compile.
//
//   spherize_harness map FILE [--methods curvature,alexa,radial,newton]
//   spherize_harness invalid FILE --expect SPHERIZE_STATUS_NAME|ANY
//   spherize_harness simplify FILE [--err E] [--samples PER_FACE]
//   spherize_harness bench [--err E] FILE...     (peer comparison, prints a table)
//   spherize_harness list DIR NAME...            (DIR/shapes.txt names exactly NAME...)
//   spherize_harness skip MESSAGE                (prints MESSAGE, exits 77)
//
// Exit status: 0 every check passed, 1 a check failed, 2 usage or I/O error,
// 77 skipped (ctest SKIP_RETURN_CODE).

#include "spherize.h"

// OpenMesh wants its IO header before the mesh kernel.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/distance.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P3 = K::Point_3;
using SM = CGAL::Surface_mesh<P3>;

struct OMTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<OMTraits>;

// ---------------------------------------------------------------- checks ---

int g_failures = 0;

void check(bool ok, const std::string& what) {
  std::printf("  [%s] %s\n", ok ? "ok" : "FAIL", what.c_str());
  if (!ok) ++g_failures;
}

void note(const std::string& what) { std::printf("  [..] %s\n", what.c_str()); }

std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

std::string last_error() {
  size_t n = spherize_last_error_message(nullptr, 0);
  std::string s(n + 1, '\0');
  spherize_last_error_message(&s[0], s.size());
  s.resize(n);
  return s;
}

std::string status_name(uint32_t s) { return spherize_status_name(s); }

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// ----------------------------------------------------------------- input ---

struct Input {
  std::string path, name;
  std::vector<double> pos;     // 3 per vertex, the file's coordinates as doubles
  std::vector<uint32_t> tri;   // 3 per face
  std::string reader;          // "OpenMesh" or "plain"
  // Metadata of the generated shapes (examples/export_shapes.rs), when present.
  int star_shaped = -1;        // -1 unknown, 0 false, 1 true
  int orientation_meta = 0;    // 0 unknown, +1 outward, -1 inward
  size_t V() const { return pos.size() / 3; }
  size_t F() const { return tri.size() / 3; }
};

std::string stem(const std::string& path) {
  size_t s = path.find_last_of('/');
  std::string b = s == std::string::npos ? path : path.substr(s + 1);
  size_t d = b.find_last_of('.');
  return d == std::string::npos ? b : b.substr(0, d);
}

std::string lower_ext(const std::string& path) {
  size_t d = path.find_last_of('.');
  std::string e = d == std::string::npos ? "" : path.substr(d + 1);
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// A plain OBJ/OFF reader: vertices in file order, polygons fan-triangulated,
// nothing merged or dropped. It is the reference the OpenMesh reading is
// compared with, and the reader of meshes OpenMesh cannot represent.
bool read_plain(const std::string& path, Input& in, std::string& err) {
  std::ifstream f(path);
  if (!f) {
    err = "cannot open " + path;
    return false;
  }
  in.pos.clear();
  in.tri.clear();
  std::vector<long> poly;
  auto add_poly = [&](size_t line_no) {
    if (poly.size() < 3) {
      err = fmt("%s:%zu: a face with %zu vertices", path.c_str(), line_no, poly.size());
      return false;
    }
    for (size_t k = 1; k + 1 < poly.size(); ++k) {
      for (long idx : {poly[0], poly[k], poly[k + 1]}) in.tri.push_back(static_cast<uint32_t>(idx));
    }
    return true;
  };
  std::string line;
  size_t line_no = 0;
  const std::string ext = lower_ext(path);
  if (ext == "obj") {
    while (std::getline(f, line)) {
      ++line_no;
      if (line.rfind("# star_shaped: ", 0) == 0) in.star_shaped = line.find("true") != std::string::npos;
      if (line.rfind("# orientation: ", 0) == 0)
        in.orientation_meta = line.find("inward") != std::string::npos ? -1 : 1;
      std::istringstream ls(line);
      std::string tag;
      ls >> tag;
      if (tag == "v") {
        std::string t[3];
        ls >> t[0] >> t[1] >> t[2];
        for (auto& s : t) {
          char* end = nullptr;
          double x = std::strtod(s.c_str(), &end);
          if (s.empty() || *end != '\0') {
            err = fmt("%s:%zu: bad coordinate '%s'", path.c_str(), line_no, s.c_str());
            return false;
          }
          in.pos.push_back(x);
        }
      } else if (tag == "f") {
        poly.clear();
        std::string tok;
        const long nv = static_cast<long>(in.pos.size() / 3);
        while (ls >> tok) {
          long i = std::strtol(tok.c_str(), nullptr, 10);  // "v", "v/vt", "v//vn", "v/vt/vn"
          long idx = i > 0 ? i - 1 : nv + i;               // negative: relative
          if (i == 0 || idx < 0 || idx >= nv) {
            err = fmt("%s:%zu: face index %ld out of range", path.c_str(), line_no, i);
            return false;
          }
          poly.push_back(idx);
        }
        if (!add_poly(line_no)) return false;
      }
    }
    return true;
  }
  if (ext == "off") {
    auto next_line = [&](std::string& out) {
      while (std::getline(f, out)) {
        ++line_no;
        size_t h = out.find('#');
        if (h != std::string::npos) out.resize(h);
        if (out.find_first_not_of(" \t\r") != std::string::npos) return true;
      }
      return false;
    };
    std::string header;
    if (!next_line(header)) {
      err = path + ": empty file";
      return false;
    }
    std::istringstream hs(header);
    std::string word;
    hs >> word;
    if (word.size() < 3 || word.substr(word.size() - 3) != "OFF") {
      err = path + ": not an OFF file";
      return false;
    }
    long nv = -1, nf = -1;
    if (!(hs >> nv >> nf)) {
      std::string counts;
      if (!next_line(counts)) return false;
      std::istringstream cs(counts);
      cs >> nv >> nf;
    }
    if (nv < 0 || nf < 0) {
      err = path + ": bad OFF counts";
      return false;
    }
    for (long v = 0; v < nv; ++v) {
      if (!next_line(line)) {
        err = path + ": truncated vertex list";
        return false;
      }
      std::istringstream ls(line);
      double x, y, z;
      if (!(ls >> x >> y >> z)) {
        err = fmt("%s:%zu: bad vertex", path.c_str(), line_no);
        return false;
      }
      in.pos.insert(in.pos.end(), {x, y, z});
    }
    for (long i = 0; i < nf; ++i) {
      if (!next_line(line)) {
        err = path + ": truncated face list";
        return false;
      }
      std::istringstream ls(line);
      long n = 0;
      ls >> n;
      poly.clear();
      for (long k = 0; k < n; ++k) {
        long idx = -1;
        ls >> idx;
        if (idx < 0 || idx >= nv) {
          err = fmt("%s:%zu: face index %ld out of range", path.c_str(), line_no, idx);
          return false;
        }
        poly.push_back(idx);
      }
      if (!add_poly(line_no)) return false;
    }
    return true;
  }
  err = path + ": unknown extension (want .obj or .off)";
  return false;
}

bool read_openmesh(const std::string& path, OMesh& m) {
  OpenMesh::IO::Options opt;  // positions and faces only
  return OpenMesh::IO::read_mesh(m, path, opt);
}

void arrays_of(const OMesh& m, std::vector<double>& pos, std::vector<uint32_t>& tri) {
  pos.clear();
  tri.clear();
  for (auto v : m.vertices()) {
    const auto& p = m.point(v);
    pos.insert(pos.end(), {p[0], p[1], p[2]});
  }
  for (auto f : m.faces())
    for (auto v : m.fv_range(f)) tri.push_back(static_cast<uint32_t>(v.idx()));
}

// Whether OpenMesh read exactly the file: same vertices in the same order, the
// same faces in the same order (each up to a rotation of its corners), and
// coordinates that are the file's numbers rounded to float.
//
// OpenMesh 9.0's OBJ and OFF readers parse coordinates as float even into a
// double-precision mesh (checked here on every file), so the harness passes
// the file's own doubles once they are shown to be what OpenMesh read: the
// 17-digit generated shapes reach the library exactly.
bool same_as_plain(const std::vector<double>& om_pos, const std::vector<uint32_t>& om_tri,
                   const Input& plain, std::string& why) {
  if (om_pos.size() != plain.pos.size() || om_tri.size() != plain.tri.size()) {
    why = fmt("OpenMesh has %zu vertices and %zu faces, the file %zu and %zu", om_pos.size() / 3,
              om_tri.size() / 3, plain.V(), plain.F());
    return false;
  }
  for (size_t i = 0; i < om_pos.size(); ++i) {
    const float a = static_cast<float>(om_pos[i]), b = static_cast<float>(plain.pos[i]);
    if (a != b && std::nextafter(a, b) != b) {
      why = fmt("vertex %zu: OpenMesh read %.9g, the file says %.17g", i / 3, om_pos[i], plain.pos[i]);
      return false;
    }
  }
  for (size_t f = 0; f < om_tri.size() / 3; ++f) {
    const uint32_t* a = &om_tri[3 * f];
    const uint32_t* b = &plain.tri[3 * f];
    bool rot = false;
    for (int r = 0; r < 3 && !rot; ++r) rot = a[r] == b[0] && a[(r + 1) % 3] == b[1] && a[(r + 2) % 3] == b[2];
    if (!rot) {
      why = fmt("face %zu: OpenMesh (%u %u %u), the file (%u %u %u)", f, a[0], a[1], a[2], b[0], b[1], b[2]);
      return false;
    }
  }
  return true;
}

// Reads FILE with OpenMesh and with the plain reader. A valid mesh must come
// out of OpenMesh exactly as the file says (a failed check otherwise); an
// invalid mesh may not be representable in OpenMesh's half-edge structure
// (it duplicates vertices at complex edges and vertices, which changes the
// very defect under test), and then the plain reader's arrays are used.
bool load(const std::string& path, bool must_be_openmesh, Input& in) {
  in.path = path;
  in.name = stem(path);
  std::string err;
  if (!read_plain(path, in, err)) {
    std::printf("error: %s\n", err.c_str());
    return false;
  }
  OMesh om;
  const bool om_ok = read_openmesh(path, om);
  std::vector<double> om_pos;
  std::vector<uint32_t> om_tri;
  if (om_ok) arrays_of(om, om_pos, om_tri);
  std::string why = "OpenMesh::IO::read_mesh failed";
  const bool same = om_ok && same_as_plain(om_pos, om_tri, in, why);
  if (same) {
    in.tri = om_tri;  // OpenMesh's faces (corners possibly rotated), the file's doubles
    in.reader = "OpenMesh";
  } else {
    in.reader = "plain";
  }
  std::printf("%s: %zu vertices, %zu faces (read with %s)\n", path.c_str(), in.V(), in.F(), in.reader.c_str());
  if (must_be_openmesh) {
    check(same, same ? "OpenMesh reads the file exactly (vertices, faces, float-rounded coordinates)"
                     : "OpenMesh reads the file exactly: " + why);
  } else if (!same) {
    note("OpenMesh cannot represent this mesh faithfully (" + why +
         "): it duplicates vertices at complex edges/vertices; using the plain reader");
    if (om_ok) {
      int32_t orient = 0;
      uint32_t s = spherize_validate(om_pos.data(), 0, om_pos.size() / 3, om_tri.data(), om_tri.size() / 3,
                                     nullptr, &orient, nullptr);
      note("for information, OpenMesh's altered version validates as " + status_name(s));
    }
  }
  return same || !must_be_openmesh;
}

// ------------------------------------------------------------ CGAL views ---

SM make_sm(const double* pos, size_t V, const std::vector<uint32_t>& tri, size_t* rejected) {
  SM sm;
  sm.reserve(static_cast<SM::size_type>(V), static_cast<SM::size_type>(tri.size() / 2),
             static_cast<SM::size_type>(tri.size() / 3));
  std::vector<SM::Vertex_index> vs(V);
  for (size_t v = 0; v < V; ++v) vs[v] = sm.add_vertex(P3(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]));
  size_t bad = 0;
  for (size_t f = 0; f < tri.size() / 3; ++f)
    if (sm.add_face(vs[tri[3 * f]], vs[tri[3 * f + 1]], vs[tri[3 * f + 2]]) == SM::null_face()) ++bad;
  if (rejected) *rejected = bad;
  return sm;
}

double bbox_diagonal(const Input& in) {
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = std::numeric_limits<double>::infinity(), hi[k] = -lo[k];
  std::vector<char> used(in.V(), 0);
  for (uint32_t v : in.tri) used[v] = 1;
  for (size_t v = 0; v < in.V(); ++v)
    if (used[v])
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], in.pos[3 * v + k]), hi[k] = std::max(hi[k], in.pos[3 * v + k]);
  return std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                   (hi[2] - lo[2]) * (hi[2] - lo[2]));
}

// Sampled one-sided Hausdorff distance from a to b (a lower bound of the true
// one): random uniform sampling with a fixed seed (deterministic), about
// `density` points per unit area plus every vertex and points on the edges.
double hausdorff(const SM& a, const SM& b, double density) {
  return PMP::approximate_Hausdorff_distance<CGAL::Sequential_tag>(
      a, b, CGAL::parameters::number_of_points_per_area_unit(density).random_seed(20240611u));
}

// Points per unit area so that a mesh of this area gets about `total` samples.
double density_for(const SM& m, double total) {
  const double area = CGAL::to_double(PMP::area(m));
  return area > 0 ? total / area : 1.0;
}

// Counts faces by CGAL::orientation(ORIGIN, a, b, c) of `sphere`.
struct OrientationCount {
  size_t positive = 0, negative = 0, zero = 0;
};

OrientationCount orientations_about(const P3& o, const double* p, const std::vector<uint32_t>& tri) {
  OrientationCount c;
  for (size_t f = 0; f < tri.size() / 3; ++f) {
    const double* a = p + 3 * tri[3 * f];
    const double* b = p + 3 * tri[3 * f + 1];
    const double* d = p + 3 * tri[3 * f + 2];
    switch (CGAL::orientation(o, P3(a[0], a[1], a[2]), P3(b[0], b[1], b[2]), P3(d[0], d[1], d[2]))) {
      case CGAL::POSITIVE: ++c.positive; break;
      case CGAL::NEGATIVE: ++c.negative; break;
      default: ++c.zero; break;
    }
  }
  return c;
}

// The covering degree of `sphere` counted exactly: the faces whose spherical
// triangle holds a point p that lies on no edge's great circle, each
// containment three CGAL::orientation(ORIGIN, u, w, p) signs (`sign` is the
// sign of a face that is not flipped: +1 outward, -1 inward). p is a positive
// combination of some face's corners; -1 when no candidate is generic.
long exact_covering_degree(const double* p, const std::vector<uint32_t>& tri, int sign) {
  const size_t F = tri.size() / 3;
  if (F == 0) return -1;
  const CGAL::Orientation want = sign > 0 ? CGAL::POSITIVE : CGAL::NEGATIVE;
  for (size_t i = 0; i < 64; ++i) {
    const size_t f0 = (i * F / 64) % F;
    const double wa = 1.0, wb = 1.0 + 0.577 * (i + 1), wc = 1.0 + 0.301 * (i + 1) * (i + 1);
    double q[3];
    for (int k = 0; k < 3; ++k)
      q[k] = wa * p[3 * tri[3 * f0] + k] + wb * p[3 * tri[3 * f0 + 1] + k] + wc * p[3 * tri[3 * f0 + 2] + k];
    const P3 pt(q[0], q[1], q[2]);
    long count = 0;
    bool generic = true;
    for (size_t f = 0; f < F && generic; ++f) {
      bool inside = true;
      for (int e = 0; e < 3 && inside; ++e) {
        const double* u = p + 3 * tri[3 * f + e];
        const double* w = p + 3 * tri[3 * f + (e + 1) % 3];
        const CGAL::Orientation o = CGAL::orientation(P3(CGAL::ORIGIN), P3(u[0], u[1], u[2]), P3(w[0], w[1], w[2]), pt);
        if (o == CGAL::ZERO) generic = false;
        inside = o == want;
      }
      if (generic && inside) ++count;
    }
    if (generic) return count;
  }
  return -1;
}

// ------------------------------------------------------------- map tests ---

struct Topology {
  int orientation = 0;  // +1 outward, -1 inward (CGAL is_outward_oriented)
};

// Checks one method on a valid mesh (with these flags and final-phase iterations; 0: the default).
void run_method(const Input& in, const Topology& topo, uint32_t method, const char* mname, uint32_t flags = 0,
                uint32_t relax_sweeps = 0) {
  std::printf("%s / %s\n", in.name.c_str(), mname);
  const size_t V = in.V(), F = in.F();
  spherize_options opt;
  spherize_options_init(&opt, sizeof opt);
  opt.method = method;
  opt.flags = flags;
  opt.relax_sweeps = relax_sweeps;
  spherize_report rep;
  std::memset(&rep, 0, sizeof rep);
  rep.struct_size = sizeof rep;
  // Output buffer with NaN fill (everything must be written on success, nothing
  // on failure) and a canary after the end (nothing written beyond 3V).
  const double canary = 8.125e300;
  std::vector<double> sphere(3 * V + 3, std::numeric_limits<double>::quiet_NaN());
  sphere[3 * V] = sphere[3 * V + 1] = sphere[3 * V + 2] = canary;

  const auto t0 = std::chrono::steady_clock::now();
  const uint32_t s = spherize_map(in.pos.data(), 0, V, in.tri.data(), F, &opt, sphere.data(), &rep);
  const double secs = seconds_since(t0);
  const std::string msg = s == SPHERIZE_OK ? "" : last_error();
  note(fmt("spherize_map: %s in %.3f s%s%s", status_name(s).c_str(), secs, msg.empty() ? "" : ": ", msg.c_str()));
  check(sphere[3 * V] == canary && sphere[3 * V + 1] == canary && sphere[3 * V + 2] == canary,
        "nothing written past 3 * vertex_count doubles");

  const char* want_name = topo.orientation > 0 ? "POSITIVE" : "NEGATIVE";

  if (s != SPHERIZE_OK) {
    bool untouched = true;
    for (size_t i = 0; i < 3 * V; ++i) untouched = untouched && std::isnan(sphere[i]);
    check(untouched, "nothing written on failure");
    check(!msg.empty(), "a failure comes with a message");
    if (method == SPHERIZE_METHOD_RADIAL) {
      check(s == SPHERIZE_NOT_STAR_SHAPED, "radial refuses only with SPHERIZE_NOT_STAR_SHAPED (got " + status_name(s) + ")");
      if (in.star_shaped == 1) check(false, "the generator says this shape IS star-shaped, yet radial refused");
      // Independent check: radial projection from the vertex centroid, with
      // CGAL's exact orientation about the centroid and about the origin.
      long double c[3] = {0, 0, 0};
      std::vector<char> used(V, 0);
      for (uint32_t v : in.tri) used[v] = 1;
      size_t n = 0;
      for (size_t v = 0; v < V; ++v)
        if (used[v]) {
          ++n;
          for (int k = 0; k < 3; ++k) c[k] += in.pos[3 * v + k];
        }
      const P3 centre(static_cast<double>(c[0] / n), static_cast<double>(c[1] / n), static_cast<double>(c[2] / n));
      const OrientationCount about = orientations_about(centre, in.pos.data(), in.tri);
      const size_t bad_about = topo.orientation > 0 ? about.negative + about.zero : about.positive + about.zero;
      std::vector<double> proj(3 * V);
      for (size_t v = 0; v < V; ++v) {
        const double d[3] = {in.pos[3 * v] - centre.x(), in.pos[3 * v + 1] - centre.y(), in.pos[3 * v + 2] - centre.z()};
        const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int k = 0; k < 3; ++k) proj[3 * v + k] = len > 0 ? d[k] / len : (k == 2 ? 1.0 : 0.0);
      }
      const OrientationCount pc = orientations_about(P3(CGAL::ORIGIN), proj.data(), in.tri);
      const size_t bad = topo.orientation > 0 ? pc.negative + pc.zero : pc.positive + pc.zero;
      check(bad > 0, fmt("CGAL confirms the mesh is not star-shaped: after radial projection from the vertex centroid "
                         "%zu of %zu faces are not %s (%zu before projection, about the centroid)",
                         bad, F, want_name, bad_about));
      spherize_distortion dist;
      std::memset(&dist, 0, sizeof dist);
      dist.struct_size = sizeof dist;
      const uint32_t ms = spherize_measure(in.pos.data(), 0, V, in.tri.data(), F, proj.data(), 0, &dist);
      check(ms == SPHERIZE_OK, "spherize_measure accepts the radial projection (" + status_name(ms) + ")");
      const size_t cg_flipped = topo.orientation > 0 ? pc.negative : pc.positive;
      check(dist.flipped == cg_flipped && dist.degenerate == pc.zero,
            fmt("spherize_measure counts the flips of that projection as CGAL does: flipped %llu (CGAL %zu), "
                "degenerate %llu (CGAL %zu)",
                static_cast<unsigned long long>(dist.flipped), cg_flipped,
                static_cast<unsigned long long>(dist.degenerate), pc.zero));
    } else if (method == SPHERIZE_METHOD_ALEXA) {
      check(s == SPHERIZE_DID_NOT_CONVERGE, "alexa refuses only with SPHERIZE_DID_NOT_CONVERGE (got " + status_name(s) + ")");
    } else {
      check(false, "the curvature method maps every valid mesh (got " + status_name(s) + ")");
    }
    return;
  }

  // Success: CGAL certifies the embedding.
  bool finite = true;
  long double worst = 0;
  size_t worst_v = 0;
  for (size_t v = 0; v < V; ++v) {
    long double q = 0;
    for (int k = 0; k < 3; ++k) {
      finite = finite && std::isfinite(sphere[3 * v + k]);
      q += static_cast<long double>(sphere[3 * v + k]) * sphere[3 * v + k];
    }
    const long double e = std::fabs(std::sqrt(q) - 1.0L);
    if (!(e <= worst)) worst = e, worst_v = v;
  }
  check(finite, "every output coordinate is written and finite");
  check(worst <= 1e-12L, fmt("every vertex on the unit sphere to 1e-12 (worst | |p| - 1 | = %.3Le at vertex %zu)", worst, worst_v));
  const OrientationCount oc = orientations_about(P3(CGAL::ORIGIN), sphere.data(), in.tri);
  const size_t good = topo.orientation > 0 ? oc.positive : oc.negative;
  const size_t flipped = topo.orientation > 0 ? oc.negative : oc.positive;
  check(good == F, fmt("CGAL::orientation(ORIGIN, a, b, c) is %s for every face: %zu flipped, %zu degenerate of %zu",
                       want_name, flipped, oc.zero, F));
  if (flipped == 0 && oc.zero == 0) {
    const long degree = exact_covering_degree(sphere.data(), in.tri, topo.orientation);
    check(degree == 1, fmt("CGAL's exact orientations count the faces over a generic point: %ld (covering degree 1)",
                           degree));
  }
  size_t rejected = 0;
  SM sm = make_sm(sphere.data(), V, in.tri, &rejected);
  const long euler = static_cast<long>(sm.number_of_vertices()) - static_cast<long>(sm.number_of_edges()) +
                     static_cast<long>(sm.number_of_faces());
  check(rejected == 0 && sm.number_of_vertices() == V && CGAL::is_closed(sm) && euler == 2,
        fmt("connectivity unchanged: the spherical Surface_mesh has the input's %zu vertices and %zu faces "
            "(%zu rejected), closed, V - E + F = %ld",
            V, F, rejected, euler));
  const auto t1 = std::chrono::steady_clock::now();
  const bool si = PMP::does_self_intersect<CGAL::Sequential_tag>(sm);
  check(!si, fmt("PMP::does_self_intersect is false on the spherical mesh (%.2f s)", seconds_since(t1)));

  // The report agrees with CGAL.
  check(rep.input_vertices == V && rep.input_faces == F,
        fmt("report: input_vertices %llu, input_faces %llu", static_cast<unsigned long long>(rep.input_vertices),
            static_cast<unsigned long long>(rep.input_faces)));
  check(rep.flipped_faces == flipped && rep.degenerate_faces == oc.zero && flipped == 0,
        fmt("report: flipped_faces %llu, degenerate_faces %llu (CGAL: %zu, %zu)",
            static_cast<unsigned long long>(rep.flipped_faces), static_cast<unsigned long long>(rep.degenerate_faces),
            flipped, oc.zero));
  spherize_distortion dist;
  std::memset(&dist, 0, sizeof dist);
  dist.struct_size = sizeof dist;
  const uint32_t ms = spherize_measure(in.pos.data(), 0, V, in.tri.data(), F, sphere.data(), 0, &dist);
  check(ms == SPHERIZE_OK && dist.flipped == flipped && dist.degenerate == oc.zero &&
            dist.covering_degree == 1,
        fmt("spherize_measure: %s, flipped %llu, degenerate %llu, covering degree %lld in the input's orientation "
            "(CGAL: %zu, %zu; orientation %d)",
            status_name(ms).c_str(), static_cast<unsigned long long>(dist.flipped),
            static_cast<unsigned long long>(dist.degenerate), static_cast<long long>(dist.covering_degree), flipped,
            oc.zero, topo.orientation));
  note(fmt("distortion: angle mean %.4g, area %.4g, conformal mean %.4g (report: angle mean %.4g, area %.4g)",
           dist.angle_mean, dist.area, dist.conformal_mean, rep.angle_distortion_mean, rep.area_distortion));
  if (method == SPHERIZE_METHOD_CURVATURE) {
    size_t nv = 0, nt = 0;
    const uint32_t ss = spherize_simplify(in.pos.data(), 0, V, in.tri.data(), F, &opt, 0, 0, &nv, &nt, nullptr,
                                          nullptr, nullptr);
    check(ss == SPHERIZE_OK && rep.simplified_vertices == nv && rep.simplified_faces == nt,
          fmt("report: step 2 left %llu vertices and %llu faces, as spherize_simplify says (%s: %zu, %zu)",
              static_cast<unsigned long long>(rep.simplified_vertices),
              static_cast<unsigned long long>(rep.simplified_faces), status_name(ss).c_str(), nv, nt));
    // Input -> simplified is a true upper bound, held to err; simplified ->
    // input is checked on sampled pieces (src/simplify.rs), within the 10%
    // sampling slack that the CGAL check below also allows.
    check(rep.hausdorff_input_to_simplified <= 0.05 * (1 + 1e-9) && rep.hausdorff_simplified_to_input <= 0.055 &&
              rep.hausdorff == std::max(rep.hausdorff_input_to_simplified, rep.hausdorff_simplified_to_input),
          fmt("report: step-2 Hausdorff %.4g = max(%.4g <= err 0.05, %.4g <= 1.1 err)", rep.hausdorff,
              rep.hausdorff_input_to_simplified, rep.hausdorff_simplified_to_input));
    note(fmt("report: path %s, base vertices %llu, fallback collapses %llu, splits %llu, relax moves %llu, "
             "total %.3f s",
             rep.path == SPHERIZE_PATH_NORMAL ? "normal" : "fallback",
             static_cast<unsigned long long>(rep.base_vertices),
             static_cast<unsigned long long>(rep.fallback_collapses), static_cast<unsigned long long>(rep.splits),
             static_cast<unsigned long long>(rep.relax_moves), rep.time_total));
  }
  if (method == SPHERIZE_METHOD_RADIAL && in.star_shaped == 0)
    note("the generator says this shape is not star-shaped, yet radial succeeded (CGAL checked the result above)");
}

bool validate_topology(const Input& in, Topology& topo) {
  int32_t orient = 0;
  size_t unref = 99;
  const uint32_t s = spherize_validate(in.pos.data(), 0, in.V(), in.tri.data(), in.F(), nullptr, &orient, &unref);
  check(s == SPHERIZE_OK, "spherize_validate accepts the mesh (" + status_name(s) + (s ? ": " + last_error() : "") + ")");
  if (s != SPHERIZE_OK) return false;
  size_t rejected = 0;
  SM sm = make_sm(in.pos.data(), in.V(), in.tri, &rejected);
  const bool closed = rejected == 0 && CGAL::is_closed(sm);
  check(closed, fmt("CGAL builds a closed Surface_mesh from the input (%zu faces rejected)", rejected));
  if (!closed) return false;
  topo.orientation = PMP::is_outward_oriented(sm) ? 1 : -1;
  check(orient == topo.orientation, fmt("spherize_validate's orientation %+d is CGAL's (is_outward_oriented: %+d)",
                                        orient, topo.orientation));
  if (in.orientation_meta != 0)
    check(in.orientation_meta == topo.orientation,
          fmt("the generator's orientation %+d is CGAL's", in.orientation_meta));
  check(unref == 0, fmt("no unreferenced vertices (%zu)", unref));
  return true;
}

int cmd_map(const std::string& path, const std::string& methods) {
  Input in;
  if (!load(path, true, in)) return 1;
  Topology topo;
  if (!validate_topology(in, topo)) return 1;
  std::stringstream ss(methods);
  std::string m;
  while (std::getline(ss, m, ',')) {
    if (m == "curvature") run_method(in, topo, SPHERIZE_METHOD_CURVATURE, "curvature");
    else if (m == "alexa") run_method(in, topo, SPHERIZE_METHOD_ALEXA, "alexa");
    else if (m == "radial") run_method(in, topo, SPHERIZE_METHOD_RADIAL, "radial");
    // the curvature method with the Newton final phase, 12 iterations (docs/results.md's runs)
    else if (m == "newton") run_method(in, topo, SPHERIZE_METHOD_CURVATURE, "newton", SPHERIZE_FLAG_NEWTON, 12);
    else {
      std::printf("error: unknown method '%s'\n", m.c_str());
      return 2;
    }
  }
  return g_failures ? 1 : 0;
}

// --------------------------------------------------------- invalid tests ---

uint64_t edge_key(uint32_t a, uint32_t b) {
  return (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
}

// Number of fans (edge-connected groups of faces) around vertex v.
size_t fans_at(const Input& in, uint32_t v) {
  std::vector<size_t> faces;
  for (size_t f = 0; f < in.F(); ++f)
    for (int k = 0; k < 3; ++k)
      if (in.tri[3 * f + k] == v) faces.push_back(f);
  std::vector<size_t> parent(faces.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::map<uint32_t, std::vector<size_t>> by_other;  // neighbour w -> faces containing edge (v, w)
  for (size_t i = 0; i < faces.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      uint32_t w = in.tri[3 * faces[i] + k];
      if (w != v) by_other[w].push_back(i);
    }
  for (auto& kv : by_other)
    for (size_t j = 1; j < kv.second.size(); ++j) parent[find(kv.second[j])] = find(kv.second[0]);
  size_t roots = 0;
  for (size_t i = 0; i < faces.size(); ++i) roots += find(i) == i;
  return roots;
}

int cmd_invalid(const std::string& path, const std::string& expect) {
  Input in;
  if (!load(path, false, in)) return 2;
  const size_t V = in.V(), F = in.F();
  std::vector<double> sphere(3 * V, std::numeric_limits<double>::quiet_NaN());
  const uint32_t s = spherize_map(in.pos.data(), 0, V, in.tri.data(), F, nullptr, sphere.data(), nullptr);
  const std::string msg = s == SPHERIZE_OK ? "" : last_error();
  note("spherize_map: " + status_name(s) + (msg.empty() ? "" : ": " + msg));
  if (expect == "ANY")
    check(s != SPHERIZE_OK && s != SPHERIZE_PANIC, "refused with a validation status");
  else
    check(status_name(s) == expect, "status is " + expect);
  bool untouched = true;
  for (double x : sphere) untouched = untouched && std::isnan(x);
  check(untouched, "nothing written on failure");
  const uint32_t sv = spherize_validate(in.pos.data(), 0, V, in.tri.data(), F, nullptr, nullptr, nullptr);
  const std::string vmsg = sv == SPHERIZE_OK ? "" : last_error();
  check(sv == s && vmsg == msg, "spherize_validate gives the same status and message");

  // The message names the problem, and the element it names really has it.
  std::map<uint64_t, int> uses;
  for (size_t f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) ++uses[edge_key(in.tri[3 * f + k], in.tri[3 * f + (k + 1) % 3])];
  std::smatch m;
  static const std::regex edge_re(R"(edge \((\d+), (\d+)\))"), vertex_re(R"(vertex (\d+))"),
      genus_re(R"(genus (?:is )?(-?[0-9.]+))");
  if (s == SPHERIZE_NON_MANIFOLD_EDGE || s == SPHERIZE_OPEN_BOUNDARY) {
    const bool named = std::regex_search(msg, m, edge_re);
    check(named, "the message names an edge \"edge (a, b)\"");
    if (named) {
      const uint32_t a = static_cast<uint32_t>(std::stoul(m[1])), b = static_cast<uint32_t>(std::stoul(m[2]));
      const int n = uses.count(edge_key(a, b)) ? uses[edge_key(a, b)] : 0;
      if (s == SPHERIZE_NON_MANIFOLD_EDGE)
        check(n > 2, fmt("edge (%u, %u) is indeed used by more than two faces (%d)", a, b, n));
      else
        check(n == 1, fmt("edge (%u, %u) is indeed used by exactly one face (%d)", a, b, n));
    }
  } else if (s == SPHERIZE_NON_MANIFOLD_VERTEX) {
    const bool named = std::regex_search(msg, m, vertex_re);
    check(named, "the message names a vertex \"vertex N\"");
    if (named) {
      const uint32_t v = static_cast<uint32_t>(std::stoul(m[1]));
      const size_t fans = v < V ? fans_at(in, v) : 0;
      check(fans > 1, fmt("vertex %u is indeed pinched: %zu fans of faces meet there", v, fans));
    }
  } else if (s == SPHERIZE_GENUS_NOT_ZERO) {
    const bool named = std::regex_search(msg, m, genus_re);
    check(named, "the message names the genus \"genus is G\"");
    if (named) {
      std::vector<char> used(V, 0);
      for (uint32_t v : in.tri) used[v] = 1;
      const long nv = std::count(used.begin(), used.end(), 1);
      const long chi = nv - static_cast<long>(uses.size()) + static_cast<long>(F);
      const double g = (2.0 - chi) / 2.0;
      check(std::stod(m[1]) == g, fmt("the genus is indeed %g (V - E + F = %ld)", g, chi));
    }
  } else if (s == SPHERIZE_DUPLICATE_FACE) {
    static const std::regex dup_re(R"(faces (\d+) and (\d+))");
    const bool named = std::regex_search(msg, m, dup_re);
    check(named, "the message names two faces \"faces f and g\"");
    if (named) {
      const size_t f = std::stoul(m[1]), g = std::stoul(m[2]);
      bool same = f < F && g < F && f != g;
      if (same) {
        uint32_t a[3] = {in.tri[3 * f], in.tri[3 * f + 1], in.tri[3 * f + 2]};
        uint32_t b[3] = {in.tri[3 * g], in.tri[3 * g + 1], in.tri[3 * g + 2]};
        std::sort(a, a + 3);
        std::sort(b, b + 3);
        same = std::equal(a, a + 3, b);
      }
      check(same, fmt("faces %zu and %zu indeed use the same three vertices", f, g));
    }
  } else {
    check(!msg.empty(), "a failure comes with a message");
  }
  return g_failures ? 1 : 0;
}

// -------------------------------------------------------- simplify tests ---

struct Simplified {
  uint32_t status = 0;
  std::string message;
  size_t nv = 0, nt = 0;
  std::vector<double> pos;
  std::vector<uint32_t> ids, tri;
  double seconds = 0;  // the second call (with buffers)
};

Simplified simplify(const Input& in, double err) {
  Simplified r;
  spherize_options opt;
  spherize_options_init(&opt, sizeof opt);
  opt.err = err;
  r.status = spherize_simplify(in.pos.data(), 0, in.V(), in.tri.data(), in.F(), &opt, 0, 0, &r.nv, &r.nt, nullptr,
                               nullptr, nullptr);
  if (r.status != SPHERIZE_OK) {
    r.message = last_error();
    return r;
  }
  // One spare slot after each buffer, with a canary: nothing may be written past the counts.
  r.pos.assign(3 * r.nv + 1, -7.0);
  r.ids.assign(r.nv + 1, 0xDEADBEEFu);
  r.tri.assign(3 * r.nt + 1, 0xDEADBEEFu);
  size_t nv2 = 0, nt2 = 0;
  const auto t0 = std::chrono::steady_clock::now();
  r.status = spherize_simplify(in.pos.data(), 0, in.V(), in.tri.data(), in.F(), &opt, r.nv, r.nt, &nv2, &nt2,
                               r.pos.data(), r.ids.data(), r.tri.data());
  r.seconds = seconds_since(t0);
  if (r.status != SPHERIZE_OK) {
    r.message = last_error();
    return r;
  }
  check(nv2 == r.nv && nt2 == r.nt, "both calls of the two-call pattern give the same counts");
  check(r.pos.back() == -7.0 && r.ids.back() == 0xDEADBEEFu && r.tri.back() == 0xDEADBEEFu,
        "nothing written past the capacities");
  r.pos.pop_back();
  r.ids.pop_back();
  r.tri.pop_back();
  return r;
}

int cmd_simplify(const std::string& path, double err, double samples) {
  Input in;
  if (!load(path, true, in)) return 1;
  Topology topo;
  if (!validate_topology(in, topo)) return 1;
  std::printf("%s / spherize_simplify, err %g\n", in.name.c_str(), err);
  Simplified r = simplify(in, err);
  check(r.status == SPHERIZE_OK, "spherize_simplify: " + status_name(r.status) + (r.message.empty() ? "" : ": " + r.message));
  if (r.status != SPHERIZE_OK) return 1;
  note(fmt("%zu -> %zu vertices, %zu -> %zu faces in %.3f s", in.V(), r.nv, in.F(), r.nt, r.seconds));
  // A too-small buffer is refused with SPHERIZE_BUFFER_TOO_SMALL and nothing written.
  if (r.nv > 0) {
    spherize_options opt;
    spherize_options_init(&opt, sizeof opt);
    opt.err = err;
    std::vector<double> small(3 * (r.nv - 1) + 3, -7.0);
    size_t a = 0, b = 0;
    const uint32_t s = spherize_simplify(in.pos.data(), 0, in.V(), in.tri.data(), in.F(), &opt, r.nv - 1, r.nt,
                                         &a, &b, small.data(), nullptr, nullptr);
    bool untouched = std::all_of(small.begin(), small.end(), [](double x) { return x == -7.0; });
    check(s == SPHERIZE_BUFFER_TOO_SMALL && untouched,
          "a buffer one vertex too small: " + status_name(s) + ", nothing written");
  }
  bool ids_ok = true;
  std::vector<char> seen(in.V(), 0);
  for (uint32_t id : r.ids) {
    ids_ok = ids_ok && id < in.V() && !seen[id];
    if (id < in.V()) seen[id] = 1;
  }
  check(ids_ok, "vertex ids are distinct input vertices");
  bool tri_ok = r.tri.size() == 3 * r.nt;
  for (uint32_t t : r.tri) tri_ok = tri_ok && t < r.nv;
  check(tri_ok, "faces index the simplified vertices");
  if (!ids_ok || !tri_ok) return 1;
  int32_t orient = 0;
  const uint32_t vs = spherize_validate(r.pos.data(), 0, r.nv, r.tri.data(), r.nt, nullptr, &orient, nullptr);
  check(vs == SPHERIZE_OK && orient == topo.orientation,
        fmt("the simplified mesh is closed, manifold, genus 0, wound like the input (%s, orientation %+d)",
            status_name(vs).c_str(), orient));
  size_t rej_a = 0, rej_b = 0;
  SM a = make_sm(in.pos.data(), in.V(), in.tri, &rej_a);
  SM b = make_sm(r.pos.data(), r.nv, r.tri, &rej_b);
  check(rej_b == 0, fmt("CGAL builds the simplified Surface_mesh (%zu faces rejected)", rej_b));
  if (rej_b != 0 || r.nt == 0) return 1;
  const double diag = bbox_diagonal(in);
  const double bound = err * diag * 1.1;
  // About `samples` points per input face on each side, at the same density.
  const double density = density_for(a, samples * in.F());
  const auto t0 = std::chrono::steady_clock::now();
  const double d_ab = hausdorff(a, b, density);
  const double d_ba = hausdorff(b, a, density);
  note(fmt("CGAL approximate_Hausdorff_distance in %.2f s (bounding-box diagonal %.6g)", seconds_since(t0), diag));
  check(d_ab <= bound, fmt("input -> simplified: %.4g of the diagonal <= err * 1.1 = %.4g", d_ab / diag, err * 1.1));
  check(d_ba <= bound, fmt("simplified -> input: %.4g of the diagonal <= err * 1.1 = %.4g", d_ba / diag, err * 1.1));
  return g_failures ? 1 : 0;
}

// ---------------------------------------------------------- peer compare ---

int cmd_bench(const std::vector<std::string>& files, double err) {
  struct Row {
    std::string name;
    size_t v0, v1;
    double t_ours, h1_ours, h2_ours, t_om, h1_om, h2_om;
    size_t v_om;
  };
  std::vector<Row> rows;
  for (const std::string& path : files) {
    Input in;
    if (!load(path, true, in)) continue;
    Simplified r = simplify(in, err);
    if (r.status != SPHERIZE_OK) {
      std::printf("%s: spherize_simplify %s: %s\n", in.name.c_str(), status_name(r.status).c_str(), r.message.c_str());
      continue;
    }
    SM a = make_sm(in.pos.data(), in.V(), in.tri, nullptr);
    SM b = make_sm(r.pos.data(), r.nv, r.tri, nullptr);
    const double diag = bbox_diagonal(in);
    const double density = density_for(a, 10.0 * in.F());
    Row row{in.name, in.V(), r.nv, r.seconds, hausdorff(a, b, density) / diag, hausdorff(b, a, density) / diag,
            0, 0, 0, 0};
    // OpenMesh: Decimater + ModQuadric (no error bound) down to our vertex count,
    // starting from the same doubles.
    OMesh om;
    read_openmesh(path, om);
    for (auto v : om.vertices())
      om.set_point(v, OMesh::Point(in.pos[3 * v.idx()], in.pos[3 * v.idx() + 1], in.pos[3 * v.idx() + 2]));
    const auto t0 = std::chrono::steady_clock::now();
    om.request_vertex_status();
    om.request_edge_status();
    om.request_face_status();
    OpenMesh::Decimater::DecimaterT<OMesh> dec(om);
    OpenMesh::Decimater::ModQuadricT<OMesh>::Handle hq;
    dec.add(hq);
    dec.module(hq).unset_max_err();
    dec.initialize();
    dec.decimate_to(r.nv);
    om.garbage_collection();
    row.t_om = seconds_since(t0);
    row.v_om = om.n_vertices();
    std::vector<double> opos;
    std::vector<uint32_t> otri;
    arrays_of(om, opos, otri);
    SM c = make_sm(opos.data(), opos.size() / 3, otri, nullptr);
    row.h1_om = hausdorff(a, c, density) / diag;
    row.h2_om = hausdorff(c, a, density) / diag;
    rows.push_back(row);
  }
  std::printf("\nPeer comparison, err %g. Hausdorff distances are CGAL approximate_Hausdorff_distance as fractions of\n"
              "the bounding-box diagonal (in->out: input sampled against the simplified mesh; out->in: the reverse).\n"
              "spherize time: one spherize_simplify call (validation, PCA, simplification). OpenMesh: DecimaterT +\n"
              "ModQuadricT (no error bound) down to the same vertex count.\n\n",
              err);
  std::printf("| mesh | vertices | spherize vertices | spherize s | spherize in->out | spherize out->in | OpenMesh vertices | "
              "OpenMesh s | OpenMesh in->out | OpenMesh out->in |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows)
    std::printf("| %s | %zu | %zu | %.3f | %.4g | %.4g | %zu | %.3f | %.4g | %.4g |\n", r.name.c_str(), r.v0, r.v1,
                r.t_ours, r.h1_ours, r.h2_ours, r.v_om, r.t_om, r.h1_om, r.h2_om);
  return 0;
}

// ------------------------------------------------------------------ misc ---

int cmd_list(const std::string& dir, const std::vector<std::string>& names) {
  std::ifstream f(dir + "/shapes.txt");
  std::vector<std::string> got;
  std::string line;
  while (std::getline(f, line))
    if (!line.empty()) got.push_back(line);
  std::string g, w;
  for (auto& s : got) g += " " + s;
  for (auto& s : names) w += " " + s;
  check(got == names, "the exported hard shapes are the ones ctest registered:\n      exported:  " + g +
                          "\n      registered:" + w + "\n      (update SPHERIZE_HARD_SHAPES in cpp_tests/CMakeLists.txt)");
  return g_failures ? 1 : 0;
}

int usage() {
  std::fprintf(stderr,
               "usage: spherize_harness map FILE [--methods curvature,alexa,radial,newton]\n"
               "       spherize_harness invalid FILE --expect STATUS_NAME|ANY\n"
               "       spherize_harness simplify FILE [--err E] [--samples PER_FACE]\n"
               "       spherize_harness bench [--err E] FILE...\n"
               "       spherize_harness list DIR NAME...\n"
               "       spherize_harness skip MESSAGE\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  if (argc < 3) return usage();
  const std::string cmd = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  auto option = [&](const std::string& key, const std::string& def) {
    for (size_t i = 0; i + 1 < args.size(); ++i)
      if (args[i] == key) {
        std::string v = args[i + 1];
        args.erase(args.begin() + static_cast<long>(i), args.begin() + static_cast<long>(i) + 2);
        return v;
      }
    return def;
  };
  uint32_t major = 0, minor = 0, patch = 0;
  const char* version = spherize_version(&major, &minor, &patch);
  if (major != SPHERIZE_VERSION_MAJOR || minor < SPHERIZE_VERSION_MINOR) {
    std::printf("error: library %s does not match the header %d.%d.%d\n", version, SPHERIZE_VERSION_MAJOR,
                SPHERIZE_VERSION_MINOR, SPHERIZE_VERSION_PATCH);
    return 1;
  }
  if (cmd == "skip") {
    for (auto& a : args) std::printf("%s ", a.c_str());
    std::printf("\n");
    return 77;
  }
  if (cmd == "map") {
    const std::string methods = option("--methods", "curvature,alexa,radial");
    if (args.size() != 1) return usage();
    return cmd_map(args[0], methods);
  }
  if (cmd == "invalid") {
    const std::string expect = option("--expect", "ANY");
    if (args.size() != 1) return usage();
    return cmd_invalid(args[0], expect);
  }
  if (cmd == "simplify") {
    const double err = std::stod(option("--err", "0.05"));
    const double samples = std::stod(option("--samples", "10"));
    if (args.size() != 1 || !(samples > 0)) return usage();
    return cmd_simplify(args[0], err, samples);
  }
  if (cmd == "bench") {
    const double err = std::stod(option("--err", "0.05"));
    return cmd_bench(args, err);
  }
  if (cmd == "list") {
    return cmd_list(args[0], std::vector<std::string>(args.begin() + 1, args.end()));
  }
  return usage();
}
