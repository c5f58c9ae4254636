#include "spinner/viewer/replay_writer.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "spinner/viewer/replay_records.h"

namespace spinner::viewer {

ReplayWriter::ReplayWriter(const std::filesystem::path& dir, const ReplayManifest& manifest)
    : dir_(dir), manifest_(manifest) {
  for (std::size_t i = 0; i < manifest_.layers.size(); ++i) {
    manifest_.layers[i].records = manifest_.layers[i].bytes = 0;
    for (std::size_t j = 0; j < i; ++j) {
      if (manifest_.layers[j].layer == manifest_.layers[i].layer) {
        throw std::invalid_argument(std::string("ReplayWriter: the layer '") + LayerName(manifest_.layers[i].layer) +
                                    "' is listed twice");
      }
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw std::runtime_error("ReplayWriter: cannot create '" + dir_.string() + "': " + ec.message());
  for (const LayerSummary& l : manifest_.layers) {
    const std::filesystem::path path = dir_ / LayerFileName(l.layer);
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) {
      for (std::FILE* g : files_) std::fclose(g);
      throw std::runtime_error("ReplayWriter: cannot create '" + path.string() + "': " + std::strerror(errno));
    }
    files_.push_back(f);
    Chunk c;
    c.layer = static_cast<int>(files_.size()) - 1;
    c.data.reserve(kChunkBytes);
    current_.push_back(std::move(c));
    pool_.emplace_back().reserve(kChunkBytes);
  }
  thread_ = std::thread([this] { Drain(); });
}

ReplayWriter::~ReplayWriter() {
  try {
    if (!finished_) Close(false);
  } catch (...) {
  }
}

int ReplayWriter::IndexOf(Layer layer) const {
  for (std::size_t i = 0; i < manifest_.layers.size(); ++i) {
    if (manifest_.layers[i].layer == layer) return static_cast<int>(i);
  }
  return -1;
}

std::uint64_t ReplayWriter::records(Layer layer) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const int i = IndexOf(layer);
  return i < 0 ? 0 : manifest_.layers[static_cast<std::size_t>(i)].records;
}

void ReplayWriter::Write(Layer layer, const std::uint8_t* payload, std::size_t bytes) {
  const int i = IndexOf(layer);
  if (i < 0) {
    throw std::invalid_argument(std::string("ReplayWriter::Write: the layer '") + LayerName(layer) +
                                "' is not one of the replay's (its manifest did not list it)");
  }
  if (bytes % 4 != 0 || bytes < 8 || bytes > 0xffffffffu) {
    throw std::invalid_argument(std::string("ReplayWriter::Write: a '") + LayerName(layer) + "' payload of " +
                                std::to_string(bytes) + " bytes (it must be a multiple of 4 and hold its f64 time)");
  }
  const double t = RecordTime(payload, bytes);
  const auto n = static_cast<std::uint32_t>(bytes);
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_ || stop_) throw std::invalid_argument("ReplayWriter::Write: after Finish()");
  Chunk& c = current_[static_cast<std::size_t>(i)];
  if (!c.data.empty() && c.data.size() + 4 + bytes > kChunkBytes) {
    full_.push_back(std::move(c));
    c = Chunk();
    c.layer = i;
    if (!pool_.empty()) {
      c.data = std::move(pool_.back());
      pool_.pop_back();
    } else {
      c.data.reserve(kChunkBytes);
    }
    wake_.notify_one();
  }
  const std::size_t at = c.data.size();
  c.data.resize(at + 4 + bytes);
  std::memcpy(c.data.data() + at, &n, 4);
  std::memcpy(c.data.data() + at + 4, payload, bytes);
  LayerSummary& s = manifest_.layers[static_cast<std::size_t>(i)];
  s.records += 1;
  s.bytes += 4 + bytes;
  if (!any_) t0_ = t1_ = t;
  any_ = true;
  t0_ = std::min(t0_, t);
  t1_ = std::max(t1_, t);
}

void ReplayWriter::Drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || !full_.empty(); });
    if (full_.empty()) return;  // stop_, and everything is written
    Chunk c = std::move(full_.front());
    full_.pop_front();
    lock.unlock();
    std::FILE* f = files_[static_cast<std::size_t>(c.layer)];
    const bool ok = c.data.empty() || std::fwrite(c.data.data(), 1, c.data.size(), f) == c.data.size();
    lock.lock();
    if (!ok && error_.empty()) {
      error_ = (dir_ / LayerFileName(manifest_.layers[static_cast<std::size_t>(c.layer)].layer)).string() + ": " +
               std::strerror(errno);
    }
    c.data.clear();
    pool_.push_back(std::move(c.data));
  }
}

void ReplayWriter::Close(bool throw_on_error) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (Chunk& c : current_) {
      if (!c.data.empty()) full_.push_back(std::move(c));
    }
    current_.clear();
    stop_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
  std::string error = error_;
  for (std::size_t i = 0; i < files_.size(); ++i) {
    if (std::fclose(files_[i]) != 0 && error.empty()) {
      error = (dir_ / LayerFileName(manifest_.layers[i].layer)).string() + ": " + std::strerror(errno);
    }
  }
  files_.clear();
  finished_ = true;
  manifest_.t0 = any_ ? t0_ : 0.0;
  manifest_.t1 = any_ ? t1_ : 0.0;
  const std::filesystem::path path = dir_ / "manifest.json";
  std::ofstream out(path);
  out << FormatManifest(manifest_);
  out.close();
  if (!out && error.empty()) error = path.string() + ": cannot write";
  if (!error.empty() && throw_on_error) throw std::runtime_error("ReplayWriter: " + error);
}

const ReplayManifest& ReplayWriter::Finish() {
  if (!finished_) Close(true);
  return manifest_;
}

}  // namespace spinner::viewer
