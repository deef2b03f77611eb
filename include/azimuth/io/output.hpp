// Safe output (host side): a file is written beside its target under a temporary name and renamed
// into place only when complete, so that a failed run never leaves a half-written file nor
// destroys the one that was there; an output that is one of the inputs is refused before
// anything is opened. Devices and pipes (/dev/stdout, a FIFO) are written directly.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace azimuth::io {

/// Throws std::runtime_error when `output` names the same file as any of `inputs` (same path or
/// the same file through another path or a link). "-" (standard input / output) is never equal.
void refuseSameFile(const std::vector<std::string>& inputs, const std::string& output);

/// True when `path` should be written through a temporary file and a rename: it does not exist
/// yet or is a regular file.
bool writesAtomically(const std::string& path);

/// A temporary path in the directory of `path`, unique to this process and call.
std::string temporaryBeside(const std::string& path);

/// How an output file is written. A regular file (or one to be made) goes to a temporary beside
/// it, renamed into place by finishOutput() with the target's permission bits; through a
/// symbolic link, the file it points to is the target (the link stays a link). A file in a
/// directory that cannot take the temporary is written in place; a read-only file is refused
/// (std::runtime_error naming it, before anything is written).
struct OutputPlan {
  std::string write_to;  ///< the file to open for writing
  std::string target;    ///< the file to rename write_to onto; empty: written in place
  int mode = -1;         ///< permission bits of the target to keep, -1: none (a new file)
};
OutputPlan planOutput(const std::string& path);
/// Renames the temporary into place (a no-op in place); throws naming `path` when it cannot.
void finishOutput(const OutputPlan& plan, const std::string& path);
/// Removes the temporary of an output not finished.
void abandonOutput(const OutputPlan& plan);
/// SIGINT, SIGTERM and SIGHUP remove the temporaries of the outputs not finished, then end the
/// process as the signal would (batch commands: an interrupted run leaves nothing behind).
void installTemporaryCleanup();
/// A temporary file or directory of the run's own (a zip's members), removed by that handler
/// too (its files first, then the directories). At most 16 at once.
void registerTemporary(const std::string& path);
void unregisterTemporary(const std::string& path);

/// Writes `text` to `path` atomically (see above). Throws std::runtime_error naming the file.
void writeFileAtomic(const std::string& path, const std::string& text);

/// Reads a whole regular file of at most `max_bytes`; "" when it does not exist. Throws when it is
/// not a regular file (a device, a FIFO: never read to the end) or is larger.
std::string readRegularFile(const std::string& path, std::size_t max_bytes);

}  // namespace azimuth::io
