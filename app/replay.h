// What `render` and `export` share: a recording opened with clear errors, the scene it was
// recorded from, and --frames ranges resolved against the frames that can be read.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "physics/analysis/coarse_grain.h"
#include "physics/io/recording.h"
#include "physics/scene/scene.h"

namespace ss::app {

// --frames N | a:b | a:b:step | a: | :b   (Python slice: frame indices a, a+step, ... < b;
// b omitted = to the last frame). N alone is the one frame N.
struct FrameRange {
  size_t first = 0;
  size_t last = 0;        // exclusive; ignored when to_end
  size_t step = 1;
  bool to_end = true;     // b omitted
  std::string text;       // as given ("" = every frame)
};
// Throws std::invalid_argument naming the option and the value ("--frames 5:3: ...").
FrameRange parse_frame_range(const std::string& s, const std::string& option = "--frames");

// The frames of a range that can be read, and what was asked for but is not there.
struct FrameSelection {
  std::vector<size_t> frames;  // readable (in the recording's intact prefix), in order
  size_t missing = 0;          // asked for, beyond the intact prefix of a damaged recording
};
// Resolves `r` against `rec`. An intact recording: a range past its end is an error
// (std::invalid_argument naming the range and the frame count). A damaged one: the frames past
// the damage count as missing (the caller renders the others, then reports them).
FrameSelection select_frames(const RecordingReader& rec, const FrameRange& r);

// Opens a recording; a missing, foreign or damaged-header file ends the command with exit 2
// and one line naming it. Damage after the header is reported on stderr as a warning.
std::unique_ptr<RecordingReader> open_recording(const std::string& path, const char* command);

// The scene a recording was made from (metadata scene_text + the run's --set overrides).
// When it cannot be parsed (another version's keys), the defaults and a warning in *warning.
Scene recording_scene(const RecordingReader& rec, std::string* warning);
// ... with the warning printed on stderr as "sandslider COMMAND: warning: ...".
Scene recording_scene(const RecordingReader& rec, const char* command);

// The coarse-graining grid of the streamlines layer, in the slider frame, as the run's frames use
// it (FrameWriter in app/run_output.cpp calls it too): 1.1 view widths wide, from the floor to
// twice the bed plus the spatula's height, so that a heap up to the spatula's top is sampled.
FlowFieldParams frame_flow_params(const Scene& s);
// ... for a view view_width_m wide (the shell's camera)
FlowFieldParams frame_flow_params(const Scene& s, double view_width_m);

// The top of the highest grain of a frame (centre + radius, in m) whose x lies in the grid's x
// range in the slider frame; -inf when there is none. What `flow` raises its grid's top to.
double grains_top_in_flow_box(const FrameSnapshot& f, const FlowFieldParams& fp);

// File names for frames of a recording: frame_NNNNN.png with NNNNN = x / spacing, x the drive's
// distance, like the run's frames (frame k at x = k * output.frames_every_mm), when every one of `frames` lies on the
// scene's frame spacing (within a quarter of it) and no two share a name; else on the recording
// spacing (output.recording_every_mm) the same way; else the recording's frame index.
// *how says which ("frames_every_mm = 1", "recording_every_mm = 0.5" or "recording frame index").
std::vector<std::string> frame_file_names(const RecordingReader& rec, const Scene& s, const std::vector<size_t>& frames,
                                          std::string* how = nullptr);

}  // namespace ss::app
