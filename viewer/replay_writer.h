#pragma once
/// @file
/// ReplayWriter: the replay folder (docs/replay.md) as a RecordSink -- each layer's
/// length-prefixed .bin file and, at Finish(), manifest.json.
///
/// Threads: Write() does no file I/O. It copies the record (its u32 length, then the payload)
/// into the layer's current chunk, an in-memory buffer of kChunkBytes, under a mutex that the
/// writer thread holds only to exchange chunks. A full chunk is handed to the writer thread,
/// which appends it to the layer's file and returns it to a pool of empty chunks, so a long
/// flight's memory stays a few chunks a layer and Write() allocates only when the pool is
/// empty (two chunks a layer are made at construction; a record larger than a chunk gets a
/// chunk of its own). The files are opened at construction, on the constructing thread.
///
/// Finish() hands over the partial chunks, waits for the writer thread, closes the files and
/// writes manifest.json with each layer's record count and file size and the time range of
/// the records; it throws std::runtime_error naming the file if a write failed. Without
/// Finish(), the destructor does the same but ignores errors.

#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "spinner/viewer/record_sink.h"
#include "spinner/viewer/replay_manifest.h"

namespace spinner::viewer {

class ReplayWriter final : public RecordSink {
 public:
  static constexpr std::size_t kChunkBytes = std::size_t{1} << 20;

  /// Creates `dir` (and its parents) and a file for each layer of `manifest.layers` (their
  /// counts ignored); the manifest's other fields go to manifest.json as they are, but for
  /// t0, t1 and the counts. @throws std::invalid_argument for a layer listed twice,
  /// std::runtime_error naming the path if the folder or a file cannot be created.
  ReplayWriter(const std::filesystem::path& dir, const ReplayManifest& manifest);
  ~ReplayWriter() override;
  ReplayWriter(const ReplayWriter&) = delete;
  ReplayWriter& operator=(const ReplayWriter&) = delete;

  /// @throws std::invalid_argument for a layer the manifest did not list, bytes not a multiple
  /// of 4 or less than 8 (the f64 time), or after Finish().
  void Write(Layer layer, const std::uint8_t* payload, std::size_t bytes) override;

  /// Writes everything and manifest.json; returns the manifest written. A second call
  /// returns the same manifest.
  const ReplayManifest& Finish();

  const std::filesystem::path& dir() const { return dir_; }
  /// Records written to `layer` so far (0 for a layer not listed).
  std::uint64_t records(Layer layer) const;

 private:
  struct Chunk {
    int layer = 0;  // index into files_
    std::vector<std::uint8_t> data;
  };
  void Drain();       // the writer thread
  void Close(bool throw_on_error);
  int IndexOf(Layer layer) const;

  std::filesystem::path dir_;
  ReplayManifest manifest_;
  std::vector<std::FILE*> files_;       // per manifest_.layers entry
  std::vector<Chunk> current_;          // per layer: the chunk Write() fills
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Chunk> full_;              // for the writer thread
  std::vector<std::vector<std::uint8_t>> pool_;  // empty chunks (capacity kept)
  bool stop_ = false, finished_ = false;
  std::string error_;                   // the first write error (the writer thread's)
  double t0_ = 0.0, t1_ = 0.0;
  bool any_ = false;
  std::thread thread_;
};

}  // namespace spinner::viewer
