#include "common/dataset/prefetch.hpp"

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

namespace omnislam::dataset {

Status PrefetchOptions::validate() const {
  if (max_events < 1) return fail("prefetch.max_events: must be >= 1, got " + std::to_string(max_events));
  if (workers < 1) return fail("prefetch.workers: must be >= 1, got " + std::to_string(workers));
  return {};
}

namespace {

// One event on its way: read by the reader thread, prepared by a worker.
struct Slot {
  std::optional<Event> event;           // empty: end of data or a read error
  std::optional<Error> read_error;
  Status prepared;
  bool ready = false;                   // event (or end/error) can be handed out
};

}  // namespace

struct PrefetchReader::State {
  std::unique_ptr<DatasetReader> reader;
  PrefetchOptions options;

  std::mutex mutex;
  std::condition_variable changed;        // any slot ready / room in the queue / a task / stop
  std::deque<std::shared_ptr<Slot>> queue;  // in reader order
  std::deque<std::shared_ptr<Slot>> tasks;  // waiting for a worker
  bool stop = false;
  bool reader_done = false;               // the reader thread hit the end or an error
  std::thread reader_thread;
  std::vector<std::thread> workers;

  void read_loop() {
    while (true) {
      {
        std::unique_lock<std::mutex> lock(mutex);
        changed.wait(lock, [&] { return stop || queue.size() < static_cast<std::size_t>(options.max_events); });
        if (stop) return;
      }
      auto slot = std::make_shared<Slot>();
      auto r = reader->next();
      const bool last = !r || !*r;
      bool needs_work = false;
      if (!r) {
        slot->read_error = r.error();
      } else if (*r) {
        slot->event = std::move(**r);
        needs_work = options.prepare && !std::holds_alternative<CalibrationEvent>(*slot->event);
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        if (stop) return;
        slot->ready = !needs_work;
        queue.push_back(slot);
        if (needs_work) tasks.push_back(slot);
        if (last) reader_done = true;
      }
      changed.notify_all();
      if (last) return;
    }
  }

  void work_loop() {
    while (true) {
      std::shared_ptr<Slot> slot;
      {
        std::unique_lock<std::mutex> lock(mutex);
        changed.wait(lock, [&] { return stop || !tasks.empty(); });
        if (stop) return;
        slot = std::move(tasks.front());
        tasks.pop_front();
      }
      Status s = options.prepare(*slot->event);  // outside the lock: the slot is this worker's alone
      {
        std::lock_guard<std::mutex> lock(mutex);
        slot->prepared = std::move(s);
        slot->ready = true;
      }
      changed.notify_all();
    }
  }

  void start() {
    stop = false;
    reader_done = false;
    reader_thread = std::thread([this] { read_loop(); });
    for (int i = 0; i < options.workers; ++i) workers.emplace_back([this] { work_loop(); });
  }

  void halt() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stop = true;
    }
    changed.notify_all();
    if (reader_thread.joinable()) reader_thread.join();
    for (std::thread& t : workers) t.join();
    workers.clear();
    queue.clear();
    tasks.clear();
  }
};

PrefetchReader::PrefetchReader(std::unique_ptr<State> state) : state_(std::move(state)) {}

PrefetchReader::~PrefetchReader() {
  if (state_) state_->halt();
}

Result<std::unique_ptr<PrefetchReader>> PrefetchReader::create(std::unique_ptr<DatasetReader> reader,
                                                               PrefetchOptions options) {
  if (auto s = options.validate(); !s) return s.error();
  if (!reader) return fail("prefetch: no dataset reader");
  auto state = std::make_unique<State>();
  state->reader = std::move(reader);
  state->options = std::move(options);
  state->start();
  return std::unique_ptr<PrefetchReader>(new PrefetchReader(std::move(state)));
}

Result<std::optional<PreparedEvent>> PrefetchReader::next() {
  State& s = *state_;
  std::unique_lock<std::mutex> lock(s.mutex);
  s.changed.wait(lock, [&] { return (!s.queue.empty() && s.queue.front()->ready) || (s.queue.empty() && s.reader_done); });
  if (s.queue.empty()) return std::optional<PreparedEvent>{};  // the end was handed out already
  std::shared_ptr<Slot> slot = s.queue.front();
  if (!slot->event) {
    // End of data or a read error: stays at the front, every later call says the same.
    if (slot->read_error) return *slot->read_error;
    return std::optional<PreparedEvent>{};
  }
  s.queue.pop_front();
  lock.unlock();
  s.changed.notify_all();  // room for the reader
  return std::optional<PreparedEvent>{PreparedEvent{std::move(*slot->event), std::move(slot->prepared)}};
}

Status PrefetchReader::rewind() {
  State& s = *state_;
  s.halt();
  Status r = s.reader->rewind();
  s.start();
  return r;
}

std::string PrefetchReader::description() const { return state_->reader->description(); }

}  // namespace omnislam::dataset
