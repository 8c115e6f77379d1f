// Cyclone DDS backend: the C API with a sertype of our own whose serdata is
// just the CDR bytes (encapsulation header included). Cyclone then sends and
// receives exactly the bytes the typed layer encodes with Fast CDR, so the
// same C++ message classes serve both vendors, and Cyclone's own readers and
// third-party C clients (idlc-generated types) see plain XCDR1.

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <vector>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>
#include <dds/ddsi/q_radmin.h>

#include "common/transport/backends.hpp"
#include "common/transport/security.hpp"

namespace omnislam::transport {


namespace {

// ---------------------------------------------------------------------------
// serdata: one sample's CDR bytes, padded with zeros to a multiple of 4
// (the protocol may read up to alignup4(size)).
// ---------------------------------------------------------------------------
struct RawSerdata {
  ddsi_serdata c;     // must be first: Cyclone hands us &c
  std::uint32_t size;  // bytes of CDR, header included
  /// The bytes, zero-padded to align4(size). A vector so that a reader holding
  /// the only reference can hand it on (RawSample) without copying.
  std::vector<std::uint8_t> bytes;
  std::uint8_t* data() { return bytes.data(); }
};

static_assert(std::is_standard_layout_v<RawSerdata>);

/// What dds_write()/dds_take() see as a sample with this sertype (C clients
/// of our library could use it; we use dds_writecdr/dds_takecdr).
struct RawCSample {
  std::uint8_t* data;
  std::uint32_t size;
};

constexpr std::uint32_t align4(std::uint32_t n) { return (n + 3u) & ~3u; }

RawSerdata* as_raw(const ddsi_serdata* d) {
  return reinterpret_cast<RawSerdata*>(const_cast<ddsi_serdata*>(d));
}

extern const ddsi_serdata_ops kSerdataOps;

RawSerdata* new_serdata(const ddsi_sertype* type, ddsi_serdata_kind kind, std::uint32_t size) {
  auto* d = new RawSerdata{};
  ddsi_serdata_init(&d->c, type, kind);
  d->size = size;
  const std::uint32_t padded = align4(size);
  d->bytes.resize(padded ? padded : 4);
  return d;
}

RawSerdata* adopt_vector(const ddsi_sertype* type, std::vector<std::uint8_t>&& bytes) {
  auto* d = new RawSerdata{};
  ddsi_serdata_init(&d->c, type, SDK_DATA);
  d->size = static_cast<std::uint32_t>(bytes.size());
  d->bytes = std::move(bytes);
  d->bytes.resize(align4(d->size), 0);  // zero padding; no-op for sizes that are multiples of 4
  return d;
}

/// The bytes of a sample we just took: moved out when no one else holds the
/// serdata (the usual case for data from the network), copied otherwise (a
/// local writer's serdata is shared with its history and other readers).
void take_bytes(ddsi_serdata* sd, std::vector<std::uint8_t>& out) {
  RawSerdata* r = as_raw(sd);
  if (ddsrt_atomic_ld32(&sd->refc) == 1) {
    out = std::move(r->bytes);
    out.resize(r->size);  // drop the padding (shrinks: no reallocation)
    r->bytes.clear();
    r->size = 0;
  } else {
    out.assign(r->data(), r->data() + r->size);
  }
}

RawSerdata* header_only(const ddsi_sertype* type, ddsi_serdata_kind kind) {
  RawSerdata* d = new_serdata(type, kind, 4);
  d->data()[1] = 1;  // CDR_LE, empty body
  return d;
}

bool sd_eqkey(const ddsi_serdata*, const ddsi_serdata*) { return true; }  // keyless
std::uint32_t sd_get_size(const ddsi_serdata* d) { return as_raw(d)->size; }

ddsi_serdata* sd_from_ser(const ddsi_sertype* type, ddsi_serdata_kind kind,
                          const nn_rdata* fragchain, std::size_t size) {
  RawSerdata* d = new_serdata(type, kind, static_cast<std::uint32_t>(size));
  std::uint32_t off = 0;
  for (const nn_rdata* frag = fragchain; frag != nullptr; frag = frag->nextfrag) {
    if (frag->maxp1 > off && frag->min <= off) {  // fragments may overlap; copy what is new
      const std::uint32_t end = std::min<std::uint32_t>(frag->maxp1, d->size);
      if (end <= off) continue;
      const unsigned char* payload =
          NN_RMSG_PAYLOADOFF(frag->rmsg, NN_RDATA_PAYLOAD_OFF(frag));
      std::memcpy(d->data() + off, payload + (off - frag->min), end - off);
      off = end;
    }
  }
  return &d->c;
}

ddsi_serdata* sd_from_ser_iov(const ddsi_sertype* type, ddsi_serdata_kind kind,
                              ddsrt_msg_iovlen_t niov, const ddsrt_iovec_t* iov,
                              std::size_t size) {
  RawSerdata* d = new_serdata(type, kind, static_cast<std::uint32_t>(size));
  std::size_t off = 0;
  for (ddsrt_msg_iovlen_t i = 0; i < niov && off < size; ++i) {
    const std::size_t n = std::min<std::size_t>(iov[i].iov_len, size - off);
    std::memcpy(d->data() + off, iov[i].iov_base, n);
    off += n;
  }
  return &d->c;
}

ddsi_serdata* sd_from_keyhash(const ddsi_sertype* type, const ddsi_keyhash*) {
  return &header_only(type, SDK_KEY)->c;
}

ddsi_serdata* sd_from_sample(const ddsi_sertype* type, ddsi_serdata_kind kind,
                             const void* sample) {
  const auto* s = static_cast<const RawCSample*>(sample);
  if (kind != SDK_DATA) return &header_only(type, kind)->c;
  RawSerdata* d = new_serdata(type, kind, s->size);
  if (s->size) std::memcpy(d->data(), s->data, s->size);
  return &d->c;
}

void sd_to_ser(const ddsi_serdata* d, std::size_t off, std::size_t sz, void* buf) {
  std::memcpy(buf, as_raw(d)->data() + off, sz);
}

ddsi_serdata* sd_to_ser_ref(const ddsi_serdata* d, std::size_t off, std::size_t sz,
                            ddsrt_iovec_t* ref) {
  ref->iov_base = as_raw(d)->data() + off;
  ref->iov_len = static_cast<ddsrt_iov_len_t>(sz);
  return ddsi_serdata_ref(d);
}

void sd_to_ser_unref(ddsi_serdata* d, const ddsrt_iovec_t*) { ddsi_serdata_unref(d); }

bool sd_to_sample(const ddsi_serdata* d, void* sample, void**, void*) {
  auto* s = static_cast<RawCSample*>(sample);
  const RawSerdata* r = as_raw(d);
  std::free(s->data);
  s->data = static_cast<std::uint8_t*>(std::malloc(r->size ? r->size : 1));
  if (!s->data) return false;
  std::memcpy(s->data, r->bytes.data(), r->size);
  s->size = r->size;
  return true;
}

ddsi_serdata* sd_to_untyped(const ddsi_serdata* d) {
  return &header_only(d->type, SDK_KEY)->c;
}

bool sd_untyped_to_sample(const ddsi_sertype*, const ddsi_serdata*, void*, void**, void*) {
  return true;  // keyless: no key fields to fill
}

void sd_free(ddsi_serdata* d) { delete as_raw(d); }

std::size_t sd_print(const ddsi_sertype*, const ddsi_serdata* d, char* buf, std::size_t size) {
  return static_cast<std::size_t>(
      std::snprintf(buf, size, "(omnislam raw CDR, %u bytes)", as_raw(d)->size));
}

void sd_get_keyhash(const ddsi_serdata*, ddsi_keyhash* buf, bool) {
  std::memset(buf->value, 0, sizeof(buf->value));
}

const ddsi_serdata_ops kSerdataOps = {
    sd_eqkey,       sd_get_size,  sd_from_ser,     sd_from_ser_iov,
    sd_from_keyhash, sd_from_sample, sd_to_ser,    sd_to_ser_ref,
    sd_to_ser_unref, sd_to_sample, sd_to_untyped, sd_untyped_to_sample,
    sd_free,        sd_print,     sd_get_keyhash,
#ifdef DDS_HAS_SHM
    nullptr, nullptr,
#endif
};

// ---------------------------------------------------------------------------
// sertype: the type name and the operations above; no type object (as Fast
// DDS, which we run without -typeobject).
// ---------------------------------------------------------------------------
void st_free(ddsi_sertype* tp) {
  ddsi_sertype_fini(tp);
  delete tp;
}
void st_zero_samples(const ddsi_sertype*, void* samples, std::size_t count) {
  std::memset(samples, 0, sizeof(RawCSample) * count);
}
void st_realloc_samples(void** ptrs, const ddsi_sertype*, void* old, std::size_t oldcount,
                        std::size_t count) {
  auto* fresh = static_cast<char*>(
      oldcount == count ? old : std::realloc(old, sizeof(RawCSample) * count));
  if (fresh && count > oldcount)
    std::memset(fresh + sizeof(RawCSample) * oldcount, 0,
                sizeof(RawCSample) * (count - oldcount));
  for (std::size_t i = 0; i < count; ++i) ptrs[i] = fresh + i * sizeof(RawCSample);
}
void st_free_samples(const ddsi_sertype*, void** ptrs, std::size_t count, dds_free_op_t op) {
  if (count == 0) return;
  if (op & DDS_FREE_CONTENTS_BIT) {
    for (std::size_t i = 0; i < count; ++i) {
      auto* s = static_cast<RawCSample*>(ptrs[i]);
      std::free(s->data);
      s->data = nullptr;
      s->size = 0;
    }
  }
  if (op & DDS_FREE_ALL_BIT) std::free(ptrs[0]);
}
bool st_equal(const ddsi_sertype*, const ddsi_sertype*) { return true; }
std::uint32_t st_hash(const ddsi_sertype*) { return 0x6f6d6e69u; }
std::size_t st_get_serialized_size(const ddsi_sertype*, const void* sample) {
  return static_cast<const RawCSample*>(sample)->size;
}
bool st_serialize_into(const ddsi_sertype*, const void* sample, void* dst, std::size_t dst_size) {
  const auto* s = static_cast<const RawCSample*>(sample);
  if (dst_size < s->size) return false;
  std::memcpy(dst, s->data, s->size);
  return true;
}

const ddsi_sertype_ops kSertypeOps = {
    ddsi_sertype_v0,
    nullptr,
    st_free,
    st_zero_samples,
    st_realloc_samples,
    st_free_samples,
    st_equal,
    st_hash,
    nullptr,  // type_id: no type information (matching on type name only)
    nullptr,  // type_map
    nullptr,  // type_info
    nullptr,  // derive_sertype: XCDR1 only
    st_get_serialized_size,
    st_serialize_into,
};

ddsi_sertype* make_sertype(const std::string& type_name) {
  auto* st = new ddsi_sertype{};
  ddsi_sertype_init(st, type_name.c_str(), &kSertypeOps, &kSerdataOps, true /*no key*/);
  st->allowed_data_representation = DDS_DATA_REPRESENTATION_FLAG_XCDR1;
  return st;
}

// ---------------------------------------------------------------------------
// QoS
// ---------------------------------------------------------------------------
struct QosHolder {
  dds_qos_t* q = dds_create_qos();
  ~QosHolder() { dds_delete_qos(q); }
};

void apply_qos(dds_qos_t* q, const QosProfile& p) {
  dds_qset_reliability(q,
                       p.reliability == Reliability::Reliable ? DDS_RELIABILITY_RELIABLE
                                                              : DDS_RELIABILITY_BEST_EFFORT,
                       static_cast<dds_duration_t>(p.max_blocking_time_s * 1e9));
  dds_qset_durability(q, p.durability == Durability::TransientLocal
                             ? DDS_DURABILITY_TRANSIENT_LOCAL
                             : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, p.history == History::KeepAll ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST,
                   p.depth);
  dds_qset_resource_limits(q, p.max_samples, 1, p.max_samples);
  if (p.durability == Durability::TransientLocal) {
    // The durability service history a late joiner receives (Cyclone reads it
    // for transient-local writers).
    dds_qset_durability_service(q, 0, p.history == History::KeepAll ? DDS_HISTORY_KEEP_ALL
                                                                     : DDS_HISTORY_KEEP_LAST,
                                p.depth, p.max_samples, 1, p.max_samples);
  }
  dds_data_representation_id_t rep = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &rep);
}

std::string rc_text(dds_return_t rc) { return dds_strretcode(rc); }

// ---------------------------------------------------------------------------
// Domains are per process: create each once (with its config), count users.
// ---------------------------------------------------------------------------
struct DomainRegistry {
  std::mutex mutex;
  std::map<int, std::pair<dds_entity_t, int>> domains;  // id -> (handle or 0, users)
  std::map<int, std::string> configs;
};
DomainRegistry& domains() {
  static DomainRegistry r;
  return r;
}

class CycloneWriter : public RawWriter {
 public:
  CycloneWriter(dds_entity_t topic, dds_entity_t writer, const ddsi_sertype* st,
                const std::string& name)
      : topic_entity_(topic), writer_(writer), sertype_(st) {
    topic_ = name;
  }
  ~CycloneWriter() override {
    dds_delete(writer_);
    dds_delete(topic_entity_);
  }
  Status write(std::vector<std::uint8_t>&& cdr) override {
    if (cdr.size() < 4) return fail(topic_ + ": sample shorter than the CDR header");
    if (cdr.size() > 0xFFFFFFF0u) return fail(topic_ + ": sample larger than 4 GB");
    RawSerdata* d = adopt_vector(sertype_, std::move(cdr));
    const dds_return_t rc = dds_writecdr(writer_, &d->c);  // takes the reference
    if (rc < 0) return fail(topic_ + ": Cyclone write failed: " + rc_text(rc));
    return {};
  }
  int matched_readers() const override {
    dds_publication_matched_status_t st{};
    dds_get_publication_matched_status(writer_, &st);
    return static_cast<int>(st.current_count);
  }
  Status wait_for_acks(std::chrono::milliseconds timeout) override {
    const dds_return_t rc = dds_wait_for_acks(writer_, DDS_MSECS(timeout.count()));
    if (rc < 0)
      return fail(topic_ + ": not all readers acknowledged within " +
                  std::to_string(timeout.count()) + " ms (" + rc_text(rc) + ")");
    return {};
  }

 private:
  dds_entity_t topic_entity_;
  dds_entity_t writer_;
  const ddsi_sertype* sertype_;
};

struct ReaderContext {
  RawCallback callback;
};

void on_data_available(dds_entity_t reader, void* arg) {
  auto* ctx = static_cast<ReaderContext*>(arg);
  ddsi_serdata* sd = nullptr;
  dds_sample_info_t info;
  while (dds_takecdr(reader, &sd, 1, &info, DDS_ANY_STATE) == 1) {
    if (info.valid_data) {
      RawSample s;
      if (sd->ops == &kSerdataOps) {
        take_bytes(sd, s.cdr);
      } else {
        const std::uint32_t size = ddsi_serdata_size(sd);
        s.cdr.resize(size);
        ddsi_serdata_to_ser(sd, 0, size, s.cdr.data());
      }
      s.source_timestamp_ns = info.source_timestamp;
      ctx->callback(std::move(s));
    }
    ddsi_serdata_unref(sd);
  }
}

class CycloneReader : public RawReader {
 public:
  CycloneReader(dds_entity_t topic, std::unique_ptr<ReaderContext> ctx, const std::string& name)
      : topic_entity_(topic), ctx_(std::move(ctx)) {
    topic_ = name;
  }
  ~CycloneReader() override {
    if (reader_) dds_delete(reader_);  // waits for a running listener to return
    dds_delete(topic_entity_);
  }
  void set_reader(dds_entity_t r) { reader_ = r; }
  int matched_writers() const override {
    dds_subscription_matched_status_t st{};
    dds_get_subscription_matched_status(reader_, &st);
    return static_cast<int>(st.current_count);
  }

 private:
  dds_entity_t topic_entity_;
  dds_entity_t reader_ = 0;
  std::unique_ptr<ReaderContext> ctx_;
};

class CycloneParticipant : public Participant {
 public:
  static Result<std::unique_ptr<Participant>> create(const TransportConfig& cfg,
                                                     QosLibrary qos) {
    auto& reg = domains();
    {
      std::lock_guard<std::mutex> lock(reg.mutex);
      auto& entry = reg.domains[cfg.domain_id];
      if (entry.second == 0 && !cfg.cyclonedds_config.empty()) {
        const std::string uri =
            "file://" + std::filesystem::absolute(cfg.cyclonedds_config).string();
        const dds_entity_t dom = dds_create_domain(static_cast<dds_domainid_t>(cfg.domain_id),
                                                   uri.c_str());
        if (dom < 0 && dom != DDS_RETCODE_PRECONDITION_NOT_MET)
          return fail(cfg.cyclonedds_config + ": Cyclone DDS rejected this configuration (" +
                      rc_text(dom) + ")");
        entry.first = dom > 0 ? dom : 0;
        reg.configs[cfg.domain_id] = cfg.cyclonedds_config;
      } else if (entry.second > 0 && cfg.cyclonedds_config != reg.configs[cfg.domain_id]) {
        return fail("Cyclone DDS domain " + std::to_string(cfg.domain_id) +
                    " already exists in this process with config '" +
                    reg.configs[cfg.domain_id] + "', not '" + cfg.cyclonedds_config + "'");
      }
      ++entry.second;
    }
    QosHolder pq;
    std::string secured;  // "" = plain; else what the error message says about it
    if (!cfg.security_dir.empty()) {
      auto files = load_security_files(cfg.security_dir,
                                       cfg.security_identity.empty() ? cfg.participant_name : cfg.security_identity);
      if (!files) {
        release_domain(cfg.domain_id);
        return files.error();
      }
      // The plug-ins ship outside the library path (Debian: libddsc0debian/).
      const std::string lib = OMNISLAM_CYCLONE_SECURITY_LIB_DIR;
      auto plugin = [&](const char* name) { return lib.empty() ? std::string(name) : lib + "/lib" + name + ".so"; };
      const std::pair<std::string, std::string> props[] = {
          {"dds.sec.auth.library.path", plugin("dds_security_auth")},
          {"dds.sec.auth.library.init", "init_authentication"},
          {"dds.sec.auth.library.finalize", "finalize_authentication"},
          {"dds.sec.crypto.library.path", plugin("dds_security_crypto")},
          {"dds.sec.crypto.library.init", "init_crypto"},
          {"dds.sec.crypto.library.finalize", "finalize_crypto"},
          {"dds.sec.access.library.path", plugin("dds_security_ac")},
          {"dds.sec.access.library.init", "init_access_control"},
          {"dds.sec.access.library.finalize", "finalize_access_control"},
          {"dds.sec.auth.identity_ca", file_uri(files->identity_ca)},
          {"dds.sec.auth.identity_certificate", file_uri(files->identity_certificate)},
          {"dds.sec.auth.private_key", file_uri(files->private_key)},
          {"dds.sec.access.permissions_ca", file_uri(files->permissions_ca)},
          {"dds.sec.access.governance", file_uri(files->governance)},
          {"dds.sec.access.permissions", file_uri(files->permissions)},
      };
      for (const auto& [k, v] : props) dds_qset_prop(pq.q, k.c_str(), v.c_str());
      secured = ", secured as '" + files->identity + "' from " + cfg.security_dir +
                ": Cyclone refused its security files, the governance or the plug-ins in '" + lib + "'";
    }
    const dds_entity_t p =
        dds_create_participant(static_cast<dds_domainid_t>(cfg.domain_id), pq.q, nullptr);
    if (p < 0) {
      release_domain(cfg.domain_id);
      return fail("Cyclone DDS: cannot create a participant in domain " +
                  std::to_string(cfg.domain_id) + " (" + rc_text(p) + ")" + secured);
    }
    auto part = std::unique_ptr<CycloneParticipant>(new CycloneParticipant(p, cfg.domain_id));
    part->qos_ = std::move(qos);
    // Built-in readers keep every endpoint discovered since they were made.
    part->publications_ = dds_create_reader(p, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
    part->subscriptions_ = dds_create_reader(p, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
    return std::unique_ptr<Participant>(std::move(part));
  }

  ~CycloneParticipant() override {
    dds_delete(participant_);
    release_domain(domain_);
  }

  Backend backend() const override { return Backend::Cyclone; }

  std::vector<DiscoveredTopic> discovered_topics() override {
    dds_guid_t own;
    const bool have_own = dds_get_guid(participant_, &own) == DDS_RETCODE_OK;
    std::map<std::string, DiscoveredTopic> by_name;
    for (const dds_entity_t reader : {publications_, subscriptions_}) {
      if (reader <= 0) continue;
      constexpr int kMax = 4096;  // endpoints in the domain, more than a vehicle has
      std::vector<void*> samples(kMax, nullptr);
      std::vector<dds_sample_info_t> infos(kMax);
      const int n = dds_read_mask(reader, samples.data(), infos.data(), kMax, kMax,
                                  DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE);
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
        if (have_own && std::memcmp(e->participant_key.v, own.v, sizeof own.v) == 0) continue;
        auto& t = by_name[e->topic_name];
        t.topic = e->topic_name;
        t.type_name = e->type_name;
        (reader == publications_ ? t.writers : t.readers)++;
      }
      if (n > 0) dds_return_loan(reader, samples.data(), n);
    }
    std::vector<DiscoveredTopic> out;
    for (auto& [name, t] : by_name) out.push_back(std::move(t));
    return out;
  }
  int domain_id() const override { return domain_; }

  Result<std::unique_ptr<RawWriter>> create_writer(const std::string& topic,
                                                   const std::string& type_name,
                                                   const QosProfile& qos) override {
    if (auto s = qos.validate(); !s) return s.error();
    auto created = create_topic(topic, type_name);
    if (!created) return created.error();
    const auto [t, st] = *created;
    QosHolder q;
    apply_qos(q.q, qos);
    const dds_entity_t w = dds_create_writer(participant_, t, q.q, nullptr);
    if (w < 0) {
      dds_delete(t);
      return fail(topic + ": Cyclone cannot create a writer with QoS '" + qos.name + "' (" +
                  rc_text(w) + ")");
    }
    return std::unique_ptr<RawWriter>(new CycloneWriter(t, w, st, topic));
  }

  Result<std::unique_ptr<RawReader>> create_reader(const std::string& topic,
                                                   const std::string& type_name,
                                                   const QosProfile& qos,
                                                   RawCallback on_sample) override {
    if (auto s = qos.validate(); !s) return s.error();
    auto created = create_topic(topic, type_name);
    if (!created) return created.error();
    const dds_entity_t t = created->first;
    auto ctx = std::make_unique<ReaderContext>(ReaderContext{std::move(on_sample)});
    dds_listener_t* listener = dds_create_listener(ctx.get());
    dds_lset_data_available(listener, on_data_available);
    QosHolder q;
    apply_qos(q.q, qos);
    auto reader = std::unique_ptr<CycloneReader>(new CycloneReader(t, std::move(ctx), topic));
    const dds_entity_t r = dds_create_reader(participant_, t, q.q, listener);
    dds_delete_listener(listener);
    if (r < 0)
      return fail(topic + ": Cyclone cannot create a reader with QoS '" + qos.name + "' (" +
                  rc_text(r) + ")");
    reader->set_reader(r);
    return std::unique_ptr<RawReader>(std::move(reader));
  }

 private:
  CycloneParticipant(dds_entity_t p, int domain) : participant_(p), domain_(domain) {}

  /// A topic entity with our raw sertype; the sertype is the one the domain
  /// actually uses (an equal one may already be registered).
  Result<std::pair<dds_entity_t, const ddsi_sertype*>> create_topic(const std::string& topic,
                                                                    const std::string& type_name) {
    ddsi_sertype* st = make_sertype(type_name);
    const dds_entity_t t =
        dds_create_topic_sertype(participant_, topic.c_str(), &st, nullptr, nullptr, nullptr);
    if (t < 0) {
      st_free(st);
      return fail(topic + ": Cyclone cannot create the topic with type " + type_name + " (" +
                  rc_text(t) + ")");
    }
    return std::make_pair(t, static_cast<const ddsi_sertype*>(st));
  }

  static void release_domain(int id) {
    auto& reg = domains();
    std::lock_guard<std::mutex> lock(reg.mutex);
    auto it = reg.domains.find(id);
    if (it == reg.domains.end()) return;
    if (--it->second.second == 0) {
      if (it->second.first > 0) dds_delete(it->second.first);
      reg.domains.erase(it);
      reg.configs.erase(id);
    }
  }

  dds_entity_t participant_;
  int domain_;
  dds_entity_t publications_ = 0;
  dds_entity_t subscriptions_ = 0;
};

}  // namespace

Result<std::unique_ptr<Participant>> create_cyclone_participant(const TransportConfig& cfg,
                                                                QosLibrary qos) {
  return CycloneParticipant::create(cfg, std::move(qos));
}

}  // namespace omnislam::transport
