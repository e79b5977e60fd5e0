#pragma once
// C3D marker files, after the C3D File Format User Guide (c3d.org): the biomechanics
// community's binary exchange format, read by Vicon Nexus, Visual3D, OpenSim, ezc3d, BTK...
//
// What the writer makes (Intel byte order by default, processor type 84):
//   block 1      header: parameter block 2, 0x50; point count; no analog; first and last frame;
//                max interpolation gap 0; SCALE negative (float storage); data start block;
//                frame rate; 0x3039 in word 150 (four-character event labels), no events, no
//                label/range section (word 148 is 0).
//   blocks 2..   parameters: POINT (USED, SCALE, RATE, DATA_START, FRAMES, LABELS[2,3...],
//                DESCRIPTIONS[2,3...], UNITS "mm"), ANALOG (USED 0, RATE 0), TRIAL
//                (ACTUAL_START_FIELD, ACTUAL_END_FIELD: 32-bit frame numbers as two words),
//                MANUFACTURER (COMPANY "mocap", SOFTWARE).
//   then         per frame, per marker, X Y Z in mm (world frame, Z up) and the fourth word.
//
// Frame numbers: C3D counts frames from 1, the rig's frame ids from 0, so C3D frame number =
// frame id + 1 (a recording with first_frame 0 is C3D frames 1..n). More than 65535 frames: the
// header's 16-bit range says 1..65535 and POINT:FRAMES is a float (the guide's advice), the
// TRIAL fields hold the true range.
//
// The fourth word of a point (a float holding a 16-bit integer): negative (-1) is a missing
// marker (gap); otherwise the high byte is the mask of the cameras that saw it (bit c =
// camera c, cameras 0..6 only: bit 7 would make the word negative) and the low byte its residual
// in steps of |POINT:SCALE| mm. A filled marker is 0: residual 0 and no cameras, as Vicon marks
// an interpolated point; a measured one has a residual of at least one step (a zero byte would
// mean "not measured").
//
// The residual step: the guide asks |POINT:SCALE| = largest |coordinate| / 32000 (so that the
// file can be converted to integer storage), which for a studio a few metres across is
// 0.03-0.1 mm. The writer takes that, kept within [0.01, 0.1] mm: a sub-millimetre residual
// (the tracker's are 0.1-1 mm) keeps two significant digits and residuals up to 2.5-25 mm fit
// the byte (larger ones are stored as 255 steps). Camera indices above 6 are not stored.
//
// The reader takes the C3D files other systems write, bends of the guide included: Intel, DEC
// or MIPS byte order (a processor byte none of those: the order the header's numbers make sense
// in), float or 16-bit integer storage, analog samples (skipped), units mm, cm or m, frame
// counts from POINT:FRAMES, POINT:LONG_FRAMES or the TRIAL fields, labels beyond 255 points in
// LABELS2, LABELS3... Where a file bends the guide it reads what the file means and says so: a
// warning naming the byte and what it assumed (C3dReadOptions::strict refuses it instead):
//  - a float fourth word that is not a small whole number: negative is a gap, as the guide
//    says, and so is 32768-65535 (the signed 16-bit word stored unsigned: 65535 for -1); other
//    bits (two 16-bit words copied into the float's bytes) are read as the word in their first
//    half;
//  - the same label on two points: the second is LABEL_2 (then _3...);
//  - parameter records pointing past the section's block count, or a section of 0 blocks: the
//    records are walked on, up to the data; a description running into the next record is cut
//    there (descriptions are not used);
//  - units other than mm, cm or m (or in capitals): mm assumed unless it is m or cm in any case;
//  - data shorter than the header says: read up to the last whole frame.
// What cannot be read (no header, a parameter section cut off, a record that cannot be walked,
// no frame rate) is an InputError naming the file and the byte offset. It never reads outside
// the file and sizes nothing from a count the file's length does not back.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "io/marker_recording.h"

namespace mocap::io {

// Byte order and float format of a C3D file (parameter header byte 4 = 83 + this).
enum class C3dProcessor : int { kIntel = 1, kDec = 2, kMips = 3 };

struct C3dWriteOptions {
  // |POINT:SCALE| in mm: the residual step (and the integer storage's unit). 0: chosen from the
  // data as above.
  double scale_mm = 0;
  bool integer_storage = false;  // 16-bit integers (X Y Z in scale steps) instead of floats
  C3dProcessor processor = C3dProcessor::kIntel;  // the others for old tools (and tests)
};

// The file's bytes. InputError when the recording cannot be stored (inconsistent, a label that
// is not printable ASCII or longer than 127 characters, more than 65535 markers, coordinates
// beyond the integer range...).
std::string EncodeC3d(const MarkerRecording& recording, const C3dWriteOptions& options = {});
// Writes them to path (RuntimeFailure naming the path if it cannot).
void WriteC3d(const MarkerRecording& recording, const std::string& path,
              const C3dWriteOptions& options = {});

// Writes a C3D file frame by frame, holding no frames in memory: the same bytes WriteC3d gives
// for the recording of the frames appended. The header and parameters are written at the first
// frame and again by Close() with the frame range; with the scale chosen from the data
// (scale_mm 0) the residual steps wait for it too (kept in a temporary file, a few bytes a
// point), and Close() writes the file again beside it and renames it over. No frame appended:
// no file. Integer storage needs an explicit scale_mm (its coordinates are in scale steps).
class C3dWriter {
 public:
  // InputError (naming path) for what the format cannot store (see EncodeC3d).
  C3dWriter(const std::string& path, double rate_hz, std::vector<std::string> labels,
            const C3dWriteOptions& options = {});
  // Closes if Close() was not called (an error message on stderr if that fails), so that a
  // session cut short by an error still leaves a whole file of its frames.
  ~C3dWriter();
  C3dWriter(const C3dWriter&) = delete;
  C3dWriter& operator=(const C3dWriter&) = delete;

  // Frame `frame_id` (a sample per label): the first sets the first frame; ids skipped since the
  // last are written as frames of missing markers (as MarkerRecording::Append keeps them).
  // InputError naming path for a frame that cannot be stored or an id not after the last;
  // RuntimeFailure naming it when the file cannot be written.
  void Append(int64_t frame_id, const MarkerRecordingFrame& frame);
  // Completes the file (RuntimeFailure naming path if it cannot); later calls do nothing.
  void Close();
  int64_t frames() const;  // written so far, skipped ids included

 private:
  struct State;
  std::unique_ptr<State> state_;
};

struct C3dReadOptions {
  bool strict = false;  // refuse every bend of the guide (an InputError) instead of reading it
};

// A C3D file's 3D points (labels trimmed of padding, positions in metres). `warnings` (may be
// null) gets one line per kind of bend read past, naming the file, the byte and what was
// assumed, with how many more places bent the same way.
MarkerRecording ReadC3d(const std::string& path, const C3dReadOptions& options = {},
                        std::vector<std::string>* warnings = nullptr);
// The same from the file's bytes; `name` stands for the file in messages.
MarkerRecording ParseC3d(std::string_view bytes, const std::string& name,
                         const C3dReadOptions& options = {},
                         std::vector<std::string>* warnings = nullptr);

}  // namespace mocap::io
