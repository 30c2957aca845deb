// SPDX-License-Identifier: BSD-3-Clause
#pragma once
/// \file
/// Reading and writing the tools' files (docs/limits.md). Reads take regular files only and
/// up to a size limit, so that /dev/zero or a FIFO is one clear error, not endless input.
/// Writes never leave half a file: the text goes to a temporary file in the target's
/// directory, is flushed with fsync and renamed over the target, which is then either the
/// old file or the complete new one; an existing file's permissions are kept. A symlink is
/// written through (its target is replaced, the link stays); a device, FIFO, socket or
/// directory is refused. Setup-time code: allocates, throws std::runtime_error
/// ("cannot ...: strerror", "not a regular file (a character device)").

#include <cstddef>
#include <istream>
#include <string>
#include <vector>

namespace parakin {

/// What read_line found.
enum class LineRead { line, too_long, binary, end };

/// The next line of `in` without its '\n', at most `max_bytes` long: `too_long` when it is
/// longer (the rest of the line is consumed, not kept), `binary` at a NUL byte (the line ends
/// there), `end` when the input has ended. Memory stays bounded on endless input.
LineRead read_line(std::istream& in, std::string& line, std::size_t max_bytes);

/// The whole of the regular file `path`, at most `max_bytes` long.
std::string read_regular_file(const std::string& path, std::size_t max_bytes);

/// The file a write to `path` replaces (`path`, or a symlink's final target), once checked:
/// a regular file or none yet, in an existing, writable directory.
std::string output_target(const std::string& path);

/// output_target of each path, and no two of them the same file. Throws naming the path.
void check_outputs(const std::vector<std::string>& paths);

/// Replaces output_target(path) with `text` atomically (atomic_file.hpp): temporary file, fsync,
/// rename. Throws std::runtime_error naming the path.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace parakin
