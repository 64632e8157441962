#include "render/video.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

namespace tracklab::render {
namespace {

std::string av_error(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

// A blocking FIFO with a capacity; close() wakes everyone and makes pop() drain then fail.
template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity) : capacity_(capacity) {}
  bool push(T item) {
    std::unique_lock lock(m_);
    not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    if (closed_) return false;
    items_.push_back(std::move(item));
    not_empty_.notify_one();
    return true;
  }
  std::optional<T> pop() {
    std::unique_lock lock(m_);
    not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
    if (items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    not_full_.notify_one();
    return item;
  }
  void close() {
    std::lock_guard lock(m_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

 private:
  std::mutex m_;
  std::condition_variable not_empty_, not_full_;
  std::deque<T> items_;
  std::size_t capacity_;
  bool closed_ = false;
};

}  // namespace

void validate(const VideoOptions& o) {
  const std::string where = "video '" + o.file.string() + "': ";
  if (o.width <= 0 || o.height <= 0 || o.width > 8192 || o.height > 8192) {
    throw std::invalid_argument(where + "size " + std::to_string(o.width) + "x" +
                                std::to_string(o.height) + " is not within 2..8192 pixels");
  }
  if (o.width % 2 || o.height % 2) {
    throw std::invalid_argument(where + "size " + std::to_string(o.width) + "x" +
                                std::to_string(o.height) +
                                " has an odd side; H.264 in yuv420p needs even width and height");
  }
  if (o.fps < 1 || o.fps > 240) {
    throw std::invalid_argument(where + "frame rate " + std::to_string(o.fps) +
                                " is not within 1..240");
  }
  if (o.crf < 0 || o.crf > 51) {
    throw std::invalid_argument(where + "crf " + std::to_string(o.crf) + " is not within 0..51");
  }
  if (o.file.empty()) throw std::invalid_argument("video: no output file given");
  // The bytes are MP4 whatever the name says: a .avi, or a run's own log.csv or xy.png (which
  // the run would then overwrite), is refused rather than written wrong.
  std::string ext = o.file.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".mp4")
    throw std::invalid_argument(where + "the video is written as MP4 (H.264): give a FILE.mp4");
}

struct VideoWriter::Impl {
  VideoOptions opt;
  AVFormatContext* fmt = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* sws = nullptr;
  std::int64_t next_pts = 0;
  bool header_written = false, finished = false;
  // Written here, renamed to opt.file once the trailer is: a video cut short (a full disk, a
  // crash) never lies under the final name unplayable.
  std::string tmp;
  bool renamed = false;

  [[noreturn]] void fail(const std::string& what, int code) const {
    throw std::runtime_error("video '" + opt.file.string() + "': " + what +
                             (code ? ": " + av_error(code) : std::string()));
  }

  void release() {
    sws_freeContext(sws), sws = nullptr;
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&codec);
    if (fmt) {
      if (fmt->pb) avio_closep(&fmt->pb);
      avformat_free_context(fmt), fmt = nullptr;
    }
    if (!tmp.empty() && !renamed) ::unlink(tmp.c_str());
  }

  void drain() {
    for (;;) {
      const int r = avcodec_receive_packet(codec, packet);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      if (r < 0) fail("encoding failed", r);
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      if (const int w = av_interleaved_write_frame(fmt, packet); w < 0) fail("write failed", w);
    }
  }
};

VideoWriter::VideoWriter(const VideoOptions& options) : impl_(std::make_unique<Impl>()) {
  validate(options);
  Impl& m = *impl_;
  m.opt = options;
  av_log_set_level(AV_LOG_ERROR);  // x264's banner and statistics are noise in a run's output
  try {
    const AVCodec* enc = avcodec_find_encoder_by_name("libx264");
    if (!enc) m.fail("this FFmpeg has no libx264 encoder", 0);
    // The muxer knows the file by the temporary's name: +faststart reopens it by name.
    static std::atomic<unsigned long> counter{0};
    m.tmp = options.file.string() + "." + std::to_string(::getpid()) + "-" +
            std::to_string(counter++) + ".tmp";
    int r = avformat_alloc_output_context2(&m.fmt, nullptr, "mp4", m.tmp.c_str());
    if (r < 0 || !m.fmt) m.fail("cannot create an MP4 muxer", r);
    m.stream = avformat_new_stream(m.fmt, nullptr);
    m.codec = avcodec_alloc_context3(enc);
    m.frame = av_frame_alloc();
    m.packet = av_packet_alloc();
    if (!m.stream || !m.codec || !m.frame || !m.packet) m.fail("out of memory", 0);
    m.codec->width = options.width;
    m.codec->height = options.height;
    m.codec->time_base = AVRational{1, options.fps};
    m.codec->framerate = AVRational{options.fps, 1};
    m.codec->pix_fmt = AV_PIX_FMT_YUV420P;
    m.codec->gop_size = 2 * options.fps;  // a keyframe every 2 s keeps seeking in a browser quick
    // swscale converts with BT.601 limited-range coefficients; say so, or players guess.
    m.codec->colorspace = AVCOL_SPC_SMPTE170M;
    m.codec->color_primaries = AVCOL_PRI_SMPTE170M;
    m.codec->color_trc = AVCOL_TRC_SMPTE170M;
    m.codec->color_range = AVCOL_RANGE_MPEG;
    if (m.fmt->oformat->flags & AVFMT_GLOBALHEADER) m.codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    AVDictionary* codec_opts = nullptr;
    av_dict_set(&codec_opts, "preset", options.preset.c_str(), 0);
    av_dict_set(&codec_opts, "crf", std::to_string(options.crf).c_str(), 0);
    r = avcodec_open2(m.codec, enc, &codec_opts);
    av_dict_free(&codec_opts);
    if (r < 0) m.fail("cannot open libx264 (preset '" + options.preset + "'?)", r);
    r = avcodec_parameters_from_context(m.stream->codecpar, m.codec);
    if (r < 0) m.fail("cannot set stream parameters", r);
    m.stream->time_base = m.codec->time_base;
    m.stream->avg_frame_rate = m.codec->framerate;

    m.frame->format = AV_PIX_FMT_YUV420P;
    m.frame->width = options.width;
    m.frame->height = options.height;
    if ((r = av_frame_get_buffer(m.frame, 0)) < 0) m.fail("cannot allocate a frame", r);
    m.sws =
        sws_getContext(options.width, options.height, AV_PIX_FMT_RGBA, options.width,
                       options.height, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
    if (!m.sws) m.fail("cannot create the RGBA to yuv420p converter", 0);

    if ((r = avio_open(&m.fmt->pb, m.tmp.c_str(), AVIO_FLAG_WRITE)) < 0) {
      m.fail("cannot open for writing", r);
    }
    AVDictionary* mux_opts = nullptr;
    av_dict_set(&mux_opts, "movflags", "+faststart", 0);  // moov first: plays while downloading
    r = avformat_write_header(m.fmt, &mux_opts);
    av_dict_free(&mux_opts);
    if (r < 0) m.fail("cannot write the MP4 header", r);
    m.header_written = true;
  } catch (...) {
    m.release();
    throw;
  }
}

VideoWriter::~VideoWriter() {
  try {
    finish();
  } catch (...) {
  }
  impl_->release();
}

void VideoWriter::write(const Image& image, int repeat) {
  Impl& m = *impl_;
  if (m.finished) m.fail("write after finish()", 0);
  if (image.width != m.opt.width || image.height != m.opt.height ||
      image.rgba.size() != std::size_t(image.width) * image.height * 4) {
    m.fail("frame is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
               ", the video " + std::to_string(m.opt.width) + "x" + std::to_string(m.opt.height),
           0);
  }
  int r = av_frame_make_writable(m.frame);  // the encoder may still reference the last one
  if (r < 0) m.fail("cannot get a writable frame", r);
  const std::uint8_t* src[1] = {image.rgba.data()};
  const int stride[1] = {image.width * 4};
  sws_scale(m.sws, src, stride, 0, image.height, m.frame->data, m.frame->linesize);
  for (int i = 0; i < repeat; ++i) {
    m.frame->pts = m.next_pts++;
    if ((r = avcodec_send_frame(m.codec, m.frame)) < 0) m.fail("encoding failed", r);
    m.drain();
  }
}

void VideoWriter::finish() {
  Impl& m = *impl_;
  if (m.finished || !m.header_written) return;
  m.finished = true;
  if (const int r = avcodec_send_frame(m.codec, nullptr); r < 0) m.fail("flush failed", r);
  m.drain();
  if (const int r = av_write_trailer(m.fmt); r < 0) m.fail("cannot write the trailer", r);
  if (const int r = avio_closep(&m.fmt->pb); r < 0) m.fail("cannot close", r);
  if (std::rename(m.tmp.c_str(), m.opt.file.c_str()) != 0)
    m.fail(std::string("cannot rename ") + m.tmp + " into place: " + std::strerror(errno), 0);
  m.renamed = true;
}

std::int64_t VideoWriter::frames() const {
  return impl_->next_pts;
}
const VideoOptions& VideoWriter::options() const {
  return impl_->opt;
}

struct Recorder::Impl {
  struct Job {
    std::shared_ptr<const Scene> scene;
    int repeat = 1;
  };
  struct Frame {
    Image image;
    int repeat = 1;
  };

  RecorderOptions opt;
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<VideoWriter> writer;
  BoundedQueue<Job> jobs;
  BoundedQueue<Frame> frames;  // rendered, waiting for the encoder
  BoundedQueue<Image> spare;   // recycled image buffers: no allocation per frame
  std::thread render_thread, encode_thread;
  std::int64_t submitted = 0;
  std::mutex finish_mutex;
  std::atomic<bool> finished{false};  // read by submit() while another thread may finish()
  std::mutex error_mutex;
  std::exception_ptr error;

  explicit Impl(const RecorderOptions& o)
      : opt(o), jobs(std::size_t(std::max(1, o.queue))), frames(3), spare(5) {}

  void set_error(std::exception_ptr e) {
    {
      std::lock_guard lock(error_mutex);
      if (!error) error = e;
    }
    jobs.close(), frames.close(), spare.close();
  }
  void rethrow() {
    std::lock_guard lock(error_mutex);
    if (error) std::rethrow_exception(error);
  }

  void render_loop() {
    try {
      while (auto job = jobs.pop()) {
        auto image = spare.pop();
        if (!image) return;
        renderer->render(*job->scene, *image);
        if (!frames.push(Frame{std::move(*image), job->repeat})) return;
      }
      frames.close();
    } catch (...) {
      set_error(std::current_exception());
    }
  }

  void encode_loop() {
    try {
      while (auto frame = frames.pop()) {
        writer->write(frame->image, frame->repeat);
        spare.push(std::move(frame->image));
      }
    } catch (...) {
      set_error(std::current_exception());
    }
  }
};

Recorder::Recorder(const RecorderOptions& options) : impl_(std::make_unique<Impl>(options)) {
  Impl& m = *impl_;
  m.opt.render.width = options.video.width;
  m.opt.render.height = options.video.height;
  validate(options.video);
  m.renderer = std::make_unique<Renderer>(m.opt.render);
  m.writer = std::make_unique<VideoWriter>(options.video);
  for (int i = 0; i < 4; ++i) m.spare.push(Image{});
  m.render_thread = std::thread([&m] { m.render_loop(); });
  m.encode_thread = std::thread([&m] { m.encode_loop(); });
}

Recorder::~Recorder() {
  try {
    finish();
  } catch (...) {
  }
}

void Recorder::prepare(const Scene& scene) {
  // The render thread may be drawing: only before the first submit() is this race-free.
  if (impl_->submitted > 0) throw std::logic_error("Recorder::prepare() after submit()");
  impl_->renderer->prepare(scene);
}

bool Recorder::due(double t) const {
  return std::floor(t * impl_->opt.video.fps + 1e-9) >= double(impl_->submitted);
}

void Recorder::submit(double t, const Scene& scene) {
  Impl& m = *impl_;
  m.rethrow();
  if (m.finished) throw std::logic_error("Recorder::submit() after finish()");
  const std::int64_t last = std::int64_t(std::floor(t * m.opt.video.fps + 1e-9));
  const std::int64_t n = last + 1 - m.submitted;
  if (n <= 0) return;
  if (!m.jobs.push(Impl::Job{std::make_shared<const Scene>(scene), int(n)})) m.rethrow();
  m.submitted += n;
}

void Recorder::finish() {
  Impl& m = *impl_;
  std::lock_guard lock(m.finish_mutex);
  if (!m.finished) {
    m.finished = true;
    m.jobs.close();  // the render thread drains it, then closes frames for the encoder
    if (m.render_thread.joinable()) m.render_thread.join();
    if (m.encode_thread.joinable()) m.encode_thread.join();
    m.writer->finish();
  }
  m.rethrow();
}

std::int64_t Recorder::frames() const {
  return impl_->submitted;
}

std::string ffmpeg_version() {
  return av_version_info();
}

}  // namespace tracklab::render
