#include "dds_util.hpp"

#include <pthread.h>
#include <sched.h>
#include <time.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <thread>

#include "exotune_link.h"

namespace exotune::link {

SecurityFiles SecurityFiles::FromPkiDir(const std::string& dir, const std::string& identity) {
  SecurityFiles f;
  f.identity_ca = dir + "/ca.pem";
  f.permissions_ca = dir + "/ca.pem";
  f.identity_certificate = dir + "/" + identity + ".cert.pem";
  f.private_key = dir + "/" + identity + ".key.pem";
  f.governance = dir + "/governance.p7s";
  f.permissions = dir + "/" + identity + ".permissions.p7s";
  return f;
}

namespace detail {

dds_return_t Check(dds_return_t rc, const std::string& what) {
  if (rc < 0) {
    std::string msg = what + ": " + dds_strretcode(rc) + " (" + std::to_string(rc) + ")";
    if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY)
      msg += " - not allowed by the permissions of this identity";
    throw std::runtime_error(msg);
  }
  return rc;
}

std::uint64_t MonotonicUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

namespace {

std::mutex g_domains_mu;
struct DomainEntry {
  dds_entity_t handle = 0;
  int refs = 0;
};
std::map<std::uint32_t, DomainEntry> g_domains;

std::string Ms(std::chrono::milliseconds ms) { return std::to_string(ms.count()) + "ms"; }

// Whether a thread of this process may take SCHED_FIFO at `priority` (Cyclone would
// otherwise fail to start the domain): asked by a thread of its own.
bool FifoPermitted(int priority) {
  bool ok = false;
  std::thread([&] {
    sched_param sp{};
    sp.sched_priority = priority;
    ok = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
  }).join();
  return ok;
}

}  // namespace

DomainRef::DomainRef(std::uint32_t domain_id, const LinkOptions& opts) : id_(domain_id) {
  if (domain_id > 230) throw std::runtime_error("DDS domain id must be 0..230");
  std::lock_guard lock(g_domains_mu);
  auto& e = g_domains[domain_id];
  if (e.refs++ > 0) return;
  // The participant lease is what a peer uses to declare us gone (kill -9, cut link).
  std::string xml = "<CycloneDDS><Domain Id=\"any\"><Discovery><LeaseDuration>" +
                    Ms(opts.participant_lease) + "</LeaseDuration></Discovery>" +
                    opts.extra_domain_xml;
  if (const int prio = opts.dds_thread_fifo_priority.value_or(0); prio > 0 && FifoPermitted(prio)) {
    xml += "<Internal><MultipleReceiveThreads>false</MultipleReceiveThreads></Internal><Threads>";
    for (const char* t : {"recv", "tev"}) {
      xml += std::string("<Thread Name=\"") + t +
             "\"><Scheduling><Class>realtime</Class><Priority>" + std::to_string(prio) +
             "</Priority></Scheduling></Thread>";
    }
    xml += "</Threads>";
  }
  xml += "</Domain></CycloneDDS>";
  std::string config;
  if (const char* env = std::getenv("CYCLONEDDS_URI"); env != nullptr && env[0] != '\0')
    config = std::string(env) + ",";
  config += xml;
  const dds_entity_t d = dds_create_domain(domain_id, config.c_str());
  if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET) {
    e.refs = 0;
    Check(d, "dds_create_domain(" + std::to_string(domain_id) + ")");
  }
  e.handle = d > 0 ? d : 0;
}

DomainRef::~DomainRef() {
  std::lock_guard lock(g_domains_mu);
  auto it = g_domains.find(id_);
  if (it == g_domains.end()) return;
  if (--it->second.refs == 0) {
    if (it->second.handle > 0) dds_delete(it->second.handle);
    g_domains.erase(it);
  }
}

Entity CreateParticipant(const LinkOptions& opts, const char* role) {
  Qos qos;
  if (opts.security) {
    const SecurityFiles& s = *opts.security;
    const std::pair<const char*, const std::string*> props[] = {
        {"dds.sec.auth.identity_ca", &s.identity_ca},
        {"dds.sec.auth.identity_certificate", &s.identity_certificate},
        {"dds.sec.auth.private_key", &s.private_key},
        {"dds.sec.access.permissions_ca", &s.permissions_ca},
        {"dds.sec.access.governance", &s.governance},
        {"dds.sec.access.permissions", &s.permissions},
    };
    for (const auto& [name, path] : props) {
      // Cyclone only says -1 for every mistake (STACK.md): name the missing file here.
      if (path->empty() || access(path->c_str(), R_OK) != 0)
        throw std::runtime_error(std::string("DDS Security: ") + name + " file '" + *path +
                                 "' is missing or unreadable");
      dds_qset_prop(qos.get(), name, ("file:" + *path).c_str());
    }
    // Set per participant, the plugins must be named too (all nine, or Cyclone refuses);
    // bare names: the Debian loader finds them in its private folder (STACK.md).
    const char* plugins[][2] = {
        {"dds.sec.auth.library.path", "dds_security_auth"},
        {"dds.sec.auth.library.init", "init_authentication"},
        {"dds.sec.auth.library.finalize", "finalize_authentication"},
        {"dds.sec.crypto.library.path", "dds_security_crypto"},
        {"dds.sec.crypto.library.init", "init_crypto"},
        {"dds.sec.crypto.library.finalize", "finalize_crypto"},
        {"dds.sec.access.library.path", "dds_security_ac"},
        {"dds.sec.access.library.init", "init_access_control"},
        {"dds.sec.access.library.finalize", "finalize_access_control"},
    };
    for (const auto& kv : plugins) dds_qset_prop(qos.get(), kv[0], kv[1]);
  }
  dds_qset_userdata(qos.get(), role, std::char_traits<char>::length(role));
  const dds_entity_t p = dds_create_participant(opts.domain_id, qos.get(), nullptr);
  if (p < 0) {
    throw std::runtime_error(
        std::string("dds_create_participant failed: ") + dds_strretcode(p) +
        (opts.security ? " (DDS Security refused the configuration; Cyclone printed the reason "
                         "on stderr: certificate/CA mismatch, subject name, unsigned or "
                         "wrongly signed governance/permissions, or a domain not in the "
                         "governance)"
                       : ""));
  }
  return Entity(p);
}

const char* TopicName(TopicRole r) {
  switch (r) {
    case TopicRole::kTelemetry:
      return "exotune_telemetry";
    case TopicRole::kStatus:
      return "exotune_status";
    case TopicRole::kParams:
      return "exotune_params";
    case TopicRole::kCommand:
      return "exotune_command";
    case TopicRole::kAck:
      return "exotune_ack";
  }
  return "?";
}

const dds_topic_descriptor_t* TopicDescriptor(TopicRole r) {
  switch (r) {
    case TopicRole::kTelemetry:
      return &exotune_msgs_Telemetry_desc;
    case TopicRole::kStatus:
      return &exotune_msgs_Status_desc;
    case TopicRole::kParams:
      return &exotune_msgs_AppliedParams_desc;
    case TopicRole::kCommand:
      return &exotune_msgs_Command_desc;
    case TopicRole::kAck:
      return &exotune_msgs_Ack_desc;
  }
  return nullptr;
}

namespace {

// What writer and reader share (they must agree for a match).
void CommonQos(TopicRole r, const LinkOptions& opts, dds_qos_t* q) {
  const dds_duration_t live = DDS_MSECS(opts.liveliness_lease.count());
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, live);
  switch (r) {
    case TopicRole::kTelemetry:
      if (opts.telemetry_reliable)
        dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(10));
      else
        dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      break;
    case TopicRole::kStatus:
    case TopicRole::kParams:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicRole::kCommand:
    case TopicRole::kAck:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      break;
  }
}

}  // namespace

void ApplyWriterQos(TopicRole r, const LinkOptions& opts, dds_qos_t* q) {
  CommonQos(r, opts, q);
  switch (r) {
    case TopicRole::kTelemetry:
      // Keep-last: a writer never blocks on a slow reader; 32 samples (128 ms) cover
      // retransmission on a healthy network.
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 32);
      break;
    case TopicRole::kStatus:
    case TopicRole::kParams:
      // A crashed or cut-off device reads NOT_ALIVE_NO_WRITERS, not DISPOSED (STACK.md).
      dds_qset_writer_data_lifecycle(q, false);
      break;
    case TopicRole::kCommand:
    case TopicRole::kAck:
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      break;
  }
}

void ApplyReaderQos(TopicRole r, const LinkOptions& opts, dds_qos_t* q) {
  CommonQos(r, opts, q);
  switch (r) {
    case TopicRole::kTelemetry:
      // STACK.md: depth 1 lost a sample when the reader fell behind.
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1024);
      break;
    case TopicRole::kStatus:
    case TopicRole::kParams:
      break;
    case TopicRole::kCommand:
      dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
      dds_qset_resource_limits(q, 4096, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
      break;
    case TopicRole::kAck:
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 256);
      break;
  }
}

Entity CreateTopic(dds_entity_t participant, TopicRole r) {
  const dds_entity_t t =
      dds_create_topic(participant, TopicDescriptor(r), TopicName(r), nullptr, nullptr);
  Check(t, std::string("dds_create_topic(") + TopicName(r) + ")");
  return Entity(t);
}

Entity CreateWriter(dds_entity_t participant, dds_entity_t topic, TopicRole r,
                    const LinkOptions& opts) {
  Qos q;
  ApplyWriterQos(r, opts, q.get());
  const dds_entity_t w = dds_create_writer(participant, topic, q.get(), nullptr);
  Check(w, std::string("dds_create_writer(") + TopicName(r) + ")");
  return Entity(w);
}

Entity CreateReader(dds_entity_t participant, dds_entity_t topic, TopicRole r,
                    const LinkOptions& opts, const dds_listener_t* listener) {
  Qos q;
  ApplyReaderQos(r, opts, q.get());
  const dds_entity_t rd = dds_create_reader(participant, topic, q.get(), listener);
  Check(rd, std::string("dds_create_reader(") + TopicName(r) + ")");
  return Entity(rd);
}

}  // namespace detail
}  // namespace exotune::link
