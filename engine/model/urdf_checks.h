// Checks of a URDF's text made before urdfdom reads it (engine/model internal): the XML
// nesting depth, bounded before TinyXML (which recurses once per level) sees the text, and
// the numbers urdfdom would read as 0 or take silently (inertia "abc", mass "1,5", "1e309").
#pragma once

#include <string>

class TiXmlDocument;

namespace armlab {

// Deeper nesting than this is refused (a URDF is about 6 levels deep; TinyXML overflowed the
// stack at 50,000).
constexpr int kMaxUrdfXmlDepth = 256;

// Throws ModelError "name:LINE: XML nested deeper than ..." when an element opens deeper than
// max_depth. Counts like TinyXML (comments, CDATA, <?...?>, <!...> and quoted attribute
// values skipped), never less deep than TinyXML would recurse.
void CheckXmlDepth(const std::string& xml, const std::string& name, int max_depth);

// Every number urdfdom reads from <link><inertial> (mass, inertia, origin) and from a
// <joint>'s origin, axis and limit is a finite number: ModelError naming the line, the link or
// joint, the element and the attribute otherwise.
void CheckUrdfNumbers(const TiXmlDocument& doc, const std::string& name);

}  // namespace armlab
