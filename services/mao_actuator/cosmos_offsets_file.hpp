#pragma once
// The COSMOS state file: the offsets COSMOS last confirmed ("set x" / "set z"
// in its pushsub replies, or an operator's CONFIRM_OFFSETS), so that a
// restarted actuator continues from where COSMOS is instead of assuming zero
// (COSMOS gives no read-back of its offsets).
//
// Format (text, one "key = value" a line, '#' comments, every key once):
//   # ...
//   telescope = nobeyama45m
//   x_mm = 12.7500
//   z_mm = -10.2000
// Written atomically: the text goes to "<path>.tmp" in the same directory,
// is fsync'ed, renamed over <path>, and the directory is fsync'ed, so after a
// crash or power loss the file holds either the old or the new offsets, never
// a mixture or nothing. Reading refuses anything else (a missing or unknown
// key, a repeated key, a value that is not a finite number, another
// telescope's file) with the line and what is wrong.

#include <optional>
#include <string>

namespace mao::services {

struct CosmosOffsets {
  double x_mm = 0.0;
  double z_mm = 0.0;
};

std::string format_cosmos_offsets(const std::string& telescope, const CosmosOffsets& offsets);

// Throws std::invalid_argument naming the line and what is wrong.
CosmosOffsets parse_cosmos_offsets(const std::string& text, const std::string& telescope);

struct RestoredOffsets {
  std::optional<CosmosOffsets> offsets;  // set when the file was read and is valid
  bool missing = false;                  // the file does not exist
  std::string problem;                   // when not set: why, naming the file
};
RestoredOffsets read_cosmos_offsets(const std::string& path, const std::string& telescope);

// "" when written (atomically, see above), else the error naming the file.
std::string write_cosmos_offsets(const std::string& path, const std::string& telescope, const CosmosOffsets& offsets);

}  // namespace mao::services
