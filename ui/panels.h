// Internal to ui/: the helpers the panel files share (not part of the UI's interface).
#pragma once

#include <imgui.h>

#include <string>
#include <vector>

#include "ui/exchange/snapshot.h"
#include "ui/scope.h"

namespace armlab::ui {

// "(?)" with a tooltip, after the last widget.
void HelpMarker(const std::string& text);
// A double slider, clamped, logarithmic on request.
bool SliderD(const char* label, double* v, double lo, double hi, const char* fmt,
             bool log_scale = false);
// SameLine() when an item `w` pixels wide still fits on the line, else the item goes below.
void SameLineIfFits(float w);
// Width of a labelled item whose frame is `frame_w` wide.
float LabelledWidth(const char* label, float frame_w);
std::string Timestamp();  // 20261216-031500
bool InputString(const char* label, std::string* s);

// The lab's scopes over the record's scope channels (any joint count); ranges and visibility
// of existing scopes are kept. SetNdoRbfSeries points the NDO and RBF scopes at joint j.
void BuildScopes(const std::vector<ChannelInfo>& channels, std::vector<ScopeConfig>& scopes,
                 int joint);
void SetNdoRbfSeries(const std::vector<ChannelInfo>& channels, std::vector<ScopeConfig>& scopes,
                     int j);

}  // namespace armlab::ui
