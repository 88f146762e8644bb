#include "json_fast.hpp"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

namespace raygrasp::detail {
namespace {

constexpr int kMaxDepth = 64;

struct Cursor {
  const char* p;
  const char* end;

  void ws() {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) ++p;
  }
  bool eat(char c) {
    ws();
    if (p < end && *p == c) {
      ++p;
      return true;
    }
    return false;
  }
  bool peek(char c) {
    ws();
    return p < end && *p == c;
  }

  // A string of printable ASCII without escapes; its contents (between the quotes) in *s.
  bool string(std::string_view* s) {
    ws();
    if (p >= end || *p != '"') return false;
    const char* b = ++p;
    while (p < end) {
      const unsigned char ch = static_cast<unsigned char>(*p);
      if (ch == '"') {
        *s = std::string_view(b, static_cast<size_t>(p - b));
        ++p;
        return true;
      }
      if (ch < 0x20 || ch >= 0x80 || ch == '\\') return false;
      ++p;
    }
    return false;
  }

  // A JSON number token, converted as nlohmann does: integer tokens through their integer value
  // (so "-0" is +0), the others correctly rounded (strtod / from_chars agree).
  bool number(double* v) {
    ws();
    const char* b = p;
    const char* q = p;
    if (q < end && *q == '-') ++q;
    if (q >= end) return false;
    if (*q == '0') {
      ++q;
    } else if (*q >= '1' && *q <= '9') {
      while (q < end && *q >= '0' && *q <= '9') ++q;
    } else {
      return false;
    }
    bool integer = true;
    if (q < end && *q == '.') {
      integer = false;
      ++q;
      if (q >= end || !(*q >= '0' && *q <= '9')) return false;
      while (q < end && *q >= '0' && *q <= '9') ++q;
    }
    if (q < end && (*q == 'e' || *q == 'E')) {
      integer = false;
      ++q;
      if (q < end && (*q == '+' || *q == '-')) ++q;
      if (q >= end || !(*q >= '0' && *q <= '9')) return false;
      while (q < end && *q >= '0' && *q <= '9') ++q;
    }
    double x = 0.0;
    const auto r = std::from_chars(b, q, x);
    if (r.ec != std::errc() || r.ptr != q || !std::isfinite(x)) return false;
    // Subnormal results: strtod and from_chars may differ in what they report; leave them to nlohmann.
    if (x != 0.0 && std::abs(x) < 2.2250738585072014e-308) return false;
    if (integer && x == 0.0) x = 0.0;  // "-0" is the integer 0 for nlohmann
    p = q;
    *v = x;
    return true;
  }

  bool literal(const char* word, size_t n) {
    if (static_cast<size_t>(end - p) < n) return false;
    for (size_t k = 0; k < n; ++k)
      if (p[k] != word[k]) return false;
    p += n;
    return true;
  }

  // Any JSON value, validated and discarded.
  bool skip(int depth) {
    if (depth > kMaxDepth) return false;
    ws();
    if (p >= end) return false;
    switch (*p) {
      case '{': {
        ++p;
        if (eat('}')) return true;
        do {
          std::string_view k;
          if (!string(&k) || !eat(':') || !skip(depth + 1)) return false;
        } while (eat(','));
        return eat('}');
      }
      case '[': {
        ++p;
        if (eat(']')) return true;
        do {
          if (!skip(depth + 1)) return false;
        } while (eat(','));
        return eat(']');
      }
      case '"': {
        std::string_view s;
        return string(&s);
      }
      case 't':
        return literal("true", 4);
      case 'f':
        return literal("false", 5);
      case 'n':
        return literal("null", 4);
      default: {
        double v;
        return number(&v);
      }
    }
  }

  bool vec3(Eigen::Vector3d* v) {
    if (!eat('[')) return false;
    for (int k = 0; k < 3; ++k) {
      if (k > 0 && !eat(',')) return false;
      if (!number(&(*v)[k])) return false;
    }
    return eat(']');
  }

  bool model(ContactModel* m) {
    std::string_view s;
    if (!string(&s)) return false;
    if (s == "point")
      *m = ContactModel::Point;
    else if (s == "soft")
      *m = ContactModel::Soft;
    else
      return false;  // nlohmann's path names it (case-insensitive names too)
    return true;
  }

  // One contact object; duplicated known keys give up.
  bool contact(Contact* c) {
    if (!eat('{')) return false;
    bool pos = false, nrm = false;
    if (eat('}')) return false;  // missing position: the nlohmann path names it
    do {
      std::string_view k;
      if (!string(&k) || !eat(':')) return false;
      if (k == "position") {
        if (pos || !vec3(&c->position)) return false;
        pos = true;
      } else if (k == "normal") {
        if (nrm || !vec3(&c->normal)) return false;
        nrm = true;
      } else if (k == "contact_model") {
        ContactModel m;
        if (c->model || !model(&m)) return false;
        c->model = m;
      } else if (k == "torsional_friction") {
        double g;
        if (c->torsional_friction_m || !number(&g)) return false;
        c->torsional_friction_m = g;
      } else if (!skip(2)) {
        return false;
      }
    } while (eat(','));
    return eat('}') && pos && nrm;
  }
};

}  // namespace

bool fastGraspLine(std::string_view line, RawGrasp* out) {
  Cursor c{line.data(), line.data() + line.size()};
  RawGrasp& r = *out;
  r = RawGrasp{};
  Grasp& g = r.grasp;
  bool origin = false, scale = false, model = false;
  if (!c.eat('{')) return false;
  if (!c.eat('}')) {
    do {
      std::string_view k;
      if (!c.string(&k) || !c.eat(':')) return false;
      if (k == "friction") {
        if (r.has_friction || !c.number(&g.friction)) return false;
        r.has_friction = true;
      } else if (k == "torque_origin") {
        if (origin || !c.vec3(&g.torque_origin)) return false;
        origin = true;
      } else if (k == "torque_scale") {
        if (scale || !c.number(&g.torque_scale)) return false;
        scale = true;
      } else if (k == "contact_model") {
        if (model || !c.model(&g.contact_model)) return false;
        model = true;
      } else if (k == "torsional_friction") {
        if (r.has_gamma || !c.number(&g.torsional_friction_m)) return false;
        r.has_gamma = true;
      } else if (k == "contacts") {
        if (r.has_contacts || !c.eat('[')) return false;
        r.has_contacts = true;
        if (!c.eat(']')) {
          do {
            Contact ct;
            if (!c.contact(&ct)) return false;
            g.contacts.push_back(ct);
          } while (c.eat(','));
          if (!c.eat(']')) return false;
        }
      } else if (!c.skip(1)) {
        return false;
      }
    } while (c.eat(','));
    if (!c.eat('}')) return false;
  }
  c.ws();
  return c.p == c.end && r.has_friction && r.has_contacts;
}

namespace {

void appendNumber(std::string* out, double x) {
  if (!std::isfinite(x)) {
    out->append("null");
    return;
  }
  char buf[64];
  char* e = nlohmann::detail::to_chars(buf, buf + sizeof buf, x);
  out->append(buf, static_cast<size_t>(e - buf));
}

}  // namespace

void appendQualityJson(std::string* out, const QualityResult& r) {
  // nlohmann's object is a std::map: keys in lexicographic order.
  out->append("{\"force_closure\":");
  out->append(r.force_closure ? "true" : "false");
  out->append(",\"iterations\":");
  char buf[24];
  const auto res = std::to_chars(buf, buf + sizeof buf, r.iterations);
  out->append(buf, static_cast<size_t>(res.ptr - buf));
  out->append(",\"lower\":");
  appendNumber(out, r.lower);
  out->append(",\"upper\":");
  appendNumber(out, r.upper);
  out->append(",\"value\":");
  appendNumber(out, r.value);
  out->append(",\"weakest_direction\":[");
  for (int k = 0; k < 6; ++k) {
    if (k) out->push_back(',');
    appendNumber(out, r.weakest_direction[k]);
  }
  out->append("]}");
}

}  // namespace raygrasp::detail
