#include "engine/model/urdf_checks.h"

#include <tinyxml.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "engine/model/model.h"

namespace armlab {
namespace {

bool NameStart(char c) {
  const auto u = static_cast<unsigned char>(c);
  return std::isalpha(u) || c == '_' || c == ':' || u >= 0x80;
}

std::string Cut(const std::string& s) {
  return s.size() <= 40 ? s : s.substr(0, 40) + "... (" + std::to_string(s.size()) + " chars)";
}

// One number as urdfdom means it: the whole text, finite. Empty: a why.
std::string NumberProblem(const std::string& text, double* out) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) return "empty, expected a number";
  // The whole text, no spaces around it (urdfdom reads " 2 " as 0).
  const std::string& t = text;
  if (std::isspace(static_cast<unsigned char>(t.front())) ||
      std::isspace(static_cast<unsigned char>(t.back())))
    return "not a number (spaces around it)";
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end == t.c_str() || *end != '\0') return "not a number";
  if (!std::isfinite(v)) {
    return errno == ERANGE ? "out of the range of a double" : "not a finite number";
  }
  *out = v;
  return {};
}

struct Checker {
  const std::string& file;

  [[noreturn]] void Fail(const TiXmlElement& e, const std::string& owner, const std::string& where,
                         const char* attr, const std::string& value, const std::string& why) const {
    throw ModelError(file + ":" + std::to_string(e.Row()) + ": " + owner + ": " + where + " " +
                     attr + "=\"" + Cut(value) + "\">: " + why);
  }

  // `count` numbers separated by spaces (1 for a scalar attribute). A missing attribute is
  // urdfdom's to judge.
  void Numbers(const TiXmlElement* e, const std::string& owner, const std::string& where,
               const char* attr, int count) const {
    if (!e) return;
    const char* raw = e->Attribute(attr);
    if (!raw) return;
    const std::string text = raw;
    if (count == 1) {
      double v = 0;
      const std::string why = NumberProblem(text, &v);
      if (!why.empty()) Fail(*e, owner, where, attr, text, why);
      return;
    }
    // Vectors: split on whitespace.
    int found = 0;
    size_t at = 0;
    while (true) {
      at = text.find_first_not_of(" \t\r\n", at);
      if (at == std::string::npos) break;
      const size_t end = text.find_first_of(" \t\r\n", at);
      const std::string part = text.substr(at, end == std::string::npos ? end : end - at);
      double v = 0;
      const std::string why = NumberProblem(part, &v);
      if (!why.empty()) {
        Fail(*e, owner, where, attr, text,
             "component " + std::to_string(found + 1) + " '" + Cut(part) + "' is " +
                 (why == "not a number" ? std::string("not a number") : why));
      }
      ++found;
      if (end == std::string::npos) break;
      at = end;
    }
    if (found != count) {
      Fail(*e, owner, where, attr, text,
           "expected " + std::to_string(count) + " numbers, found " + std::to_string(found));
    }
  }

  void Origin(const TiXmlElement* parent, const std::string& owner, const std::string& in) const {
    const TiXmlElement* o = parent ? parent->FirstChildElement("origin") : nullptr;
    Numbers(o, owner, in + "<origin", "xyz", 3);
    Numbers(o, owner, in + "<origin", "rpy", 3);
  }

  void Link(const TiXmlElement& link) const {
    const char* n = link.Attribute("name");
    const std::string owner = std::string("link '") + Cut(n ? n : "") + "'";
    for (const TiXmlElement* in = link.FirstChildElement("inertial"); in;
         in = in->NextSiblingElement("inertial")) {
      Numbers(in->FirstChildElement("mass"), owner, "<inertial><mass", "value", 1);
      for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"})
        Numbers(in->FirstChildElement("inertia"), owner, "<inertial><inertia", a, 1);
      Origin(in, owner, "<inertial>");
    }
  }

  void Joint(const TiXmlElement& joint) const {
    const char* n = joint.Attribute("name");
    const std::string owner = std::string("joint '") + Cut(n ? n : "") + "'";
    Origin(&joint, owner, "");
    Numbers(joint.FirstChildElement("axis"), owner, "<axis", "xyz", 3);
    for (const char* a : {"lower", "upper", "effort", "velocity"})
      Numbers(joint.FirstChildElement("limit"), owner, "<limit", a, 1);
  }
};

}  // namespace

void CheckXmlDepth(const std::string& xml, const std::string& name, int max_depth) {
  const size_t n = xml.size();
  int depth = 0, line = 1;
  size_t i = 0;
  // Skips to just after `end` (counting lines); false when the text ends first.
  auto skip_to = [&](const char* end, size_t from) {
    const size_t at = xml.find(end, from);
    const size_t stop = at == std::string::npos ? n : at + std::strlen(end);
    for (size_t k = i; k < stop; ++k) line += xml[k] == '\n';
    i = stop;
  };
  while (i < n) {
    const char c = xml[i];
    if (c != '<') {
      line += c == '\n';
      ++i;
      continue;
    }
    if (xml.compare(i, 4, "<!--") == 0) {
      skip_to("-->", i + 4);
    } else if (xml.compare(i, 9, "<![CDATA[") == 0) {
      skip_to("]]>", i + 9);
    } else if (i + 1 < n && (xml[i + 1] == '!' || xml[i + 1] == '?' || xml[i + 1] == '/')) {
      if (xml[i + 1] == '/' && depth > 0) --depth;
      skip_to(">", i + 2);  // TinyXML ends these at the first '>' too
    } else if (i + 1 < n && NameStart(xml[i + 1])) {
      const int start_line = line;
      size_t j = i + 1;
      char quote = 0;
      for (; j < n; ++j) {
        const char ch = xml[j];
        line += ch == '\n';
        if (quote) {
          if (ch == quote) quote = 0;
        } else if (ch == '"' || ch == '\'') {
          quote = ch;
        } else if (ch == '>') {
          break;
        }
      }
      const bool self_closing = j < n && xml[j - 1] == '/';
      if (!self_closing && ++depth > max_depth) {
        throw ModelError(name + ":" + std::to_string(start_line) +
                         ": XML error: elements nested deeper than " + std::to_string(max_depth) +
                         " levels (a URDF needs about 6)");
      }
      i = j + 1;
    } else {
      ++i;
    }
  }
}

void CheckUrdfNumbers(const TiXmlDocument& doc, const std::string& name) {
  const TiXmlElement* robot = doc.RootElement();
  if (!robot) return;
  const Checker check{name};
  for (const TiXmlElement* e = robot->FirstChildElement("link"); e;
       e = e->NextSiblingElement("link"))
    check.Link(*e);
  for (const TiXmlElement* e = robot->FirstChildElement("joint"); e;
       e = e->NextSiblingElement("joint"))
    check.Joint(*e);
}

}  // namespace armlab
