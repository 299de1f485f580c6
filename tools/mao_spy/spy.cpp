#include "spy.hpp"

#include <dds/dds.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <iomanip>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "cli/number_option.hpp"
#include "cli/parse.hpp"
#include "dds_layer/domain.hpp"
#include "dds_layer/entity.hpp"
#include "dds_layer/qos_match.hpp"
#include "sample_json.hpp"
#include "type_tree.hpp"

namespace mao::spy {

namespace {

namespace dl = mao::dds_layer;
using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr int kExitNotFound = 4;
constexpr int kExitDds = 5;
constexpr int kExitType = 6;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

struct Options {
  int domain = 0;
  std::string dds_config;
  double wait_s = 2.0;
  bool as_json = false;
  bool include_self = false;
  std::string topic;
  long count = 0;          // 0: no limit
  double duration_s = 0;   // 0: until a signal
};

json ns_or_null(std::int64_t ns) { return ns == dl::kInfinite ? json(nullptr) : json(ns); }

json qos_json(const dl::QosSummary& q, bool is_writer) {
  json j;
  j["reliability"] = dl::to_string(q.reliability);
  j["durability"] = dl::to_string(q.durability);
  j["history"] = dl::to_string(q.history);
  if (q.history == dl::HistoryKind::kKeepLast) j["depth"] = q.history_depth;
  j["deadline_ns"] = ns_or_null(q.deadline_ns);
  j["latency_budget_ns"] = q.latency_budget_ns;
  j["liveliness"] = dl::to_string(q.liveliness);
  j["lease_duration_ns"] = ns_or_null(q.lease_duration_ns);
  j["ownership"] = dl::to_string(q.ownership);
  if (is_writer && q.ownership == dl::OwnershipKind::kExclusive) j["ownership_strength"] = q.ownership_strength;
  j["destination_order"] = dl::to_string(q.destination_order);
  j["presentation"] = dl::to_string(q.presentation);
  j["partitions"] = q.partitions;
  j["user_data"] = q.user_data;
  json reps = json::array();
  for (auto r : q.data_representation) reps.push_back(r == 0 ? "XCDR1" : r == 2 ? "XCDR2" : std::to_string(r));
  j["data_representation"] = reps;
  return j;
}

const dl::ParticipantInfo* find_participant(const dl::Discovery& d, const std::string& guid) {
  for (const auto& p : d.participants) {
    if (p.guid == guid) return &p;
  }
  return nullptr;
}

// "mao-controller[1234]@host" (or the participant's GUID when it sent none).
std::string who(const dl::Discovery& d, const dl::EndpointInfo& e) {
  const auto* p = find_participant(d, e.participant_guid);
  if (p == nullptr || p->process_name.empty()) return "participant " + e.participant_guid;
  std::string name = p->process_name;
  if (auto slash = name.rfind('/'); slash != std::string::npos) name = name.substr(slash + 1);
  return name + "[" + p->pid + "]@" + p->host;
}

std::string joined(const std::vector<std::string>& parts, const char* sep) {
  std::string s;
  for (const auto& p : parts) s += (s.empty() ? "" : sep) + p;
  return s;
}

std::string printable(const std::string& bytes) {
  std::string s;
  for (unsigned char c : bytes) {
    if (c >= 0x20 && c < 0x7f) {
      s += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      s += hex;
    }
  }
  return s;
}

// The verdict on an endpoint and a peer of the other side.
dl::MatchVerdict match_of(const dl::EndpointInfo& e, const dl::EndpointInfo& peer) {
  const auto& w = e.is_writer ? e : peer;
  const auto& r = e.is_writer ? peer : e;
  return dl::match(w.qos, w.type, r.qos, r.type);
}

// Whether a writer and a reader (`e` and `peer`, either way round) differ by
// partition only, and by design: another reader of the reader's participant
// on the same topic matches the writer. A participant that reads several
// partitions of a topic with one reader each (every mao_status reader: one
// per service's partition, dds_layer/status_partition.hpp) gets the
// writer's data through that one; its other readers are meant not to. A
// partition none of the reader participant's readers shares (a telescope id
// misspelt) is a mismatch and stays one.
bool partition_by_design(const dl::MatchVerdict& verdict, const dl::EndpointInfo& e, const dl::EndpointInfo& peer,
                         const std::vector<const dl::EndpointInfo*>& topic_endpoints) {
  const bool partition_only =
      verdict.reasons.size() == 1 && verdict.reasons.front().rfind("partition:", 0) == 0;
  if (!partition_only) return false;
  const auto& writer = e.is_writer ? e : peer;
  const auto& reader = e.is_writer ? peer : e;
  for (const auto* other : topic_endpoints) {
    if (other != &reader && !other->is_writer && other->participant_guid == reader.participant_guid &&
        match_of(writer, *other).matched) {
      return true;
    }
  }
  return false;
}

}  // namespace

json listing(const dl::Discovery& discovery, bool include_self) {
  std::set<std::string> self;
  for (const auto& p : discovery.participants) {
    if (p.is_self) self.insert(p.guid);
  }
  json out;
  json participants = json::array();
  for (const auto& p : discovery.participants) {
    if (p.is_self && !include_self) continue;
    json j;
    j["guid"] = p.guid;
    j["process"] = p.process_name;
    j["pid"] = p.pid;
    j["host"] = p.host;
    j["user_data"] = p.user_data;
    participants.push_back(std::move(j));
  }
  out["participants"] = std::move(participants);

  std::map<std::string, std::vector<const dl::EndpointInfo*>> by_topic;
  for (const auto& e : discovery.endpoints) {
    if (!include_self && self.count(e.participant_guid) != 0) continue;
    by_topic[e.topic].push_back(&e);
  }
  for (const auto& t : discovery.topics) by_topic.try_emplace(t.name);

  json topics = json::array();
  for (auto& [name, endpoints] : by_topic) {
    std::sort(endpoints.begin(), endpoints.end(), [&](const auto* a, const auto* b) {
      return std::tie(a->is_writer, a->participant_guid, a->guid) > std::tie(b->is_writer, b->participant_guid, b->guid);
    });
    json t;
    t["name"] = name;
    std::set<std::string> types;
    for (const auto* e : endpoints) types.insert(e->type);
    for (const auto& dt : discovery.topics) {
      if (dt.name == name) types.insert(dt.type);
    }
    t["types"] = std::vector<std::string>(types.begin(), types.end());
    json writers = json::array();
    json readers = json::array();
    for (const auto* e : endpoints) {
      json j;
      j["guid"] = e->guid;
      j["participant"] = e->participant_guid;
      j["who"] = who(discovery, *e);
      j["type"] = e->type;
      j["type_information"] = e->type_info != nullptr;
      j["qos"] = qos_json(e->qos, e->is_writer);
      json matched = json::array();
      json incompatible = json::array();
      json other_partition = json::array();
      for (const auto* peer : endpoints) {
        if (peer->is_writer == e->is_writer) continue;
        const auto verdict = match_of(*e, *peer);
        if (verdict.matched) {
          matched.push_back(json{{"guid", peer->guid}, {"who", who(discovery, *peer)}});
        } else if (partition_by_design(verdict, *e, *peer, endpoints)) {
          other_partition.push_back(json{{"guid", peer->guid}, {"who", who(discovery, *peer)}});
        } else {
          incompatible.push_back(json{{"guid", peer->guid}, {"who", who(discovery, *peer)}, {"reasons", verdict.reasons}});
        }
      }
      j["matched"] = std::move(matched);
      j["incompatible"] = std::move(incompatible);
      j["other_partition"] = std::move(other_partition);
      (e->is_writer ? writers : readers).push_back(std::move(j));
    }
    t["writers"] = std::move(writers);
    t["readers"] = std::move(readers);
    topics.push_back(std::move(t));
  }
  out["topics"] = std::move(topics);
  out["topic_discovery"] = discovery.topic_discovery && !discovery.topics.empty();
  return out;
}

void print_listing(const json& l, std::ostream& out) {
  out << "PARTICIPANTS (" << l["participants"].size() << ")\n";
  out << std::left << std::setw(38) << "  GUID" << std::setw(24) << "PROCESS" << std::setw(8) << "PID"
      << std::setw(16) << "HOST" << "USER_DATA\n";
  for (const auto& p : l["participants"]) {
    std::string process = p["process"].get<std::string>();
    if (auto slash = process.rfind('/'); slash != std::string::npos) process = process.substr(slash + 1);
    std::ostringstream row;
    row << std::left << "  " << std::setw(36) << p["guid"].get<std::string>() << std::setw(24) << process
        << std::setw(8) << p["pid"].get<std::string>() << std::setw(16) << p["host"].get<std::string>()
        << printable(p["user_data"].get<std::string>());
    std::string text = row.str();
    text.erase(text.find_last_not_of(' ') + 1);
    out << text << "\n";
  }
  out << "\nTOPICS (" << l["topics"].size() << ")\n";
  for (const auto& t : l["topics"]) {
    std::vector<std::string> types;
    for (const auto& ty : t["types"]) types.push_back(ty.get<std::string>());
    out << "  " << t["name"].get<std::string>() << "  [" << joined(types, ", ") << "]  " << t["writers"].size()
        << " writer(s), " << t["readers"].size() << " reader(s)\n";
    for (const char* side : {"writers", "readers"}) {
      for (const auto& e : t[side]) {
        const auto& q = e["qos"];
        std::ostringstream qos;
        qos << q["reliability"].get<std::string>() << " " << q["durability"].get<std::string>() << " "
            << q["history"].get<std::string>();
        if (q.contains("depth")) qos << " " << q["depth"].get<int>();
        qos << " deadline "
            << (q["deadline_ns"].is_null() ? std::string("inf") : dl::duration_text(q["deadline_ns"].get<std::int64_t>()));
        if (q["ownership"] != "shared") qos << " " << q["ownership"].get<std::string>();
        std::vector<std::string> parts;
        for (const auto& p : q["partitions"]) parts.push_back("\"" + p.get<std::string>() + "\"");
        if (!parts.empty()) qos << " partitions " << joined(parts, ",");
        out << "    " << (std::string(side) == "writers" ? "W " : "R ") << std::setw(34) << e["who"].get<std::string>()
            << " " << qos.str();
        if (!q["user_data"].get<std::string>().empty()) out << "  user_data \"" << printable(q["user_data"].get<std::string>()) << "\"";
        out << "\n";
        out << "        matched " << e["matched"].size();
        if (!e["other_partition"].empty()) {
          out << " (and " << e["other_partition"].size()
              << " in another partition of a participant matched here: by design)";
        }
        for (const auto& bad : e["incompatible"]) {
          std::vector<std::string> reasons;
          for (const auto& r : bad["reasons"]) reasons.push_back(r.get<std::string>());
          out << "; INCOMPATIBLE with " << bad["who"].get<std::string>() << " (" << joined(reasons, "; ") << ")";
        }
        out << "\n";
      }
    }
  }
}

dl::QosSummary reader_qos_for(const std::vector<const dl::EndpointInfo*>& writers) {
  dl::QosSummary r;
  r.reliability = dl::ReliabilityKind::kReliable;
  r.durability = dl::DurabilityKind::kTransientLocal;
  r.history = dl::HistoryKind::kKeepLast;
  r.history_depth = 64;
  bool default_partition = false;
  std::set<std::string> partitions;
  for (const auto* w : writers) {
    r.reliability = std::min(r.reliability, w->qos.reliability);
    r.durability = std::min(r.durability, w->qos.durability);
    if (w->qos.ownership == dl::OwnershipKind::kExclusive) r.ownership = dl::OwnershipKind::kExclusive;
    if (w->qos.partitions.empty()) default_partition = true;
    for (const auto& p : w->qos.partitions) {
      if (p.empty()) default_partition = true;
      partitions.insert(p);
    }
  }
  if (!partitions.empty()) {
    if (default_partition) partitions.insert("");
    r.partitions.assign(partitions.begin(), partitions.end());
  }
  // What the writers write (each its first; none listed: XCDR1). Cyclone
  // refuses XCDR1 on a reader of an appendable or mutable type.
  std::set<std::int16_t> written;
  for (const auto* w : writers) {
    written.insert(w->qos.data_representation.empty() ? std::int16_t{DDS_DATA_REPRESENTATION_XCDR1}
                                                      : w->qos.data_representation.front());
  }
  r.data_representation.assign(written.begin(), written.end());
  return r;
}

namespace {

dl::QosPtr to_qos(const dl::QosSummary& s) {
  dl::QosPtr q(dds_create_qos(), &dds_delete_qos);
  dds_qset_reliability(q.get(), s.reliability == dl::ReliabilityKind::kReliable ? DDS_RELIABILITY_RELIABLE
                                                                               : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_SECS(1));
  dds_qset_durability(q.get(), static_cast<dds_durability_kind_t>(s.durability));
  dds_qset_history(q.get(), s.history == dl::HistoryKind::kKeepAll ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST,
                   s.history_depth);
  dds_qset_ownership(q.get(), static_cast<dds_ownership_kind_t>(s.ownership));
  if (!s.partitions.empty()) {
    std::vector<const char*> names;
    for (const auto& p : s.partitions) names.push_back(p.c_str());
    dds_qset_partition(q.get(), static_cast<uint32_t>(names.size()), names.data());
  }
  if (!s.data_representation.empty()) {
    dds_qset_data_representation(q.get(), static_cast<uint32_t>(s.data_representation.size()),
                                 s.data_representation.data());
  }
  return q;
}

class Session {
 public:
  // A plain participant: in no application's partition (mao's Participant
  // puts its endpoints in the telescope's), its own readers say which.
  explicit Session(const Options& o)
      : description_(dl::configure_domain(o.domain, o.dds_config)),
        participant_(o.domain),
        builtin_(participant_.get()) {}
  const dl::DomainParticipant& participant() const { return participant_; }
  const dl::BuiltinTopics& builtin() const { return builtin_; }

 private:
  std::string description_;
  dl::DomainParticipant participant_;  // the last of this process: deletes the domain (entity.hpp)
  dl::BuiltinTopics builtin_;
};

void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

std::string topics_seen(const dl::Discovery& d, const std::string& own) {
  std::set<std::string> names;
  for (const auto& e : d.endpoints) {
    if (e.participant_guid != own) names.insert(e.topic);
  }
  return names.empty() ? std::string("none") : joined(std::vector<std::string>(names.begin(), names.end()), ", ");
}

// A session that has waited up to --wait for a remote endpoint of the topic
// with type information (a writer preferred: it waits on while it has only
// seen readers).
class TopicProbe {
 public:
  explicit TopicProbe(const Options& o) : o_(o), session_(o) {
    const auto deadline =
        Clock::now() + cli::to_duration<Clock::duration>(o.wait_s, "--wait");
    for (;;) {
      discovery_ = session_.builtin().snapshot();
      writers_.clear();
      typed_ = nullptr;
      for (const auto& e : discovery_.endpoints) {
        if (e.topic != o.topic || e.participant_guid == session_.builtin().own_guid()) continue;
        if (e.is_writer) writers_.push_back(&e);
        if (e.type_info != nullptr && (typed_ == nullptr || (e.is_writer && !typed_->is_writer))) typed_ = &e;
      }
      if ((typed_ != nullptr && typed_->is_writer) || Clock::now() >= deadline || g_stop) return;
      sleep_s(0.05);
    }
  }
  // Whether an endpoint with type information was found; if not, says so on `err`.
  bool found(std::ostream& err) const {
    if (typed_ != nullptr) return true;
    err << "mao-spy: no writer or reader of topic '" << o_.topic << "' with type information found on domain "
        << o_.domain << " within " << o_.wait_s
        << " s (topics seen: " << topics_seen(discovery_, session_.builtin().own_guid()) << ")\n";
    return false;
  }
  const Session& session() const { return session_; }
  const dl::EndpointInfo& typed() const { return *typed_; }
  const std::vector<const dl::EndpointInfo*>& writers() const { return writers_; }

 private:
  const Options& o_;
  Session session_;
  dl::Discovery discovery_;  // what writers_ and typed_ point into
  std::vector<const dl::EndpointInfo*> writers_;
  const dl::EndpointInfo* typed_ = nullptr;
};

struct Descriptor {
  dds_topic_descriptor_t* d = nullptr;
  ~Descriptor() {
    if (d != nullptr) dds_delete_topic_descriptor(d);
  }
};

int build_descriptor(const Session& s, const dl::EndpointInfo& typed, const Options& o, Descriptor& desc,
                     std::ostream& err) {
  // On failure Cyclone 0.10.2 leaves a freed descriptor in its out
  // parameter (deleting it crashes): keep it only on success.
  dds_topic_descriptor_t* built = nullptr;
  const dds_return_t rc = dds_create_topic_descriptor(DDS_FIND_SCOPE_GLOBAL, s.participant().get(), typed.type_info,
                                                      DDS_SECS(5), &built);
  if (rc == DDS_RETCODE_OK) {
    desc.d = built;
    return 0;
  }
  err << "mao-spy: cannot rebuild type " << typed.type << " of topic '" << o.topic
      << "' from its type information: dds_create_topic_descriptor: " << dds_strretcode(rc);
  if (rc == DDS_RETCODE_UNSUPPORTED) {
    err << " (Cyclone 0.10.2's type builder refuses some types, e.g. a key that is a bounded string)";
  }
  err << "\n";
  return kExitType;
}

int run_type(const Options& o, std::ostream& out, std::ostream& err) {
  const TopicProbe probe(o);
  if (!probe.found(err)) return kExitNotFound;
  TypeTree tree(probe.session().participant().get(), DDS_SECS(5));
  const TypeNode* top = tree.resolve_top(probe.typed().type_info);
  if (top == nullptr) {
    err << "mao-spy: no complete type for topic '" << o.topic << "': " << tree.error() << "\n";
    return kExitType;
  }
  json j;
  j["topic"] = o.topic;
  j["type"] = describe(*top);
  // The nested structs and unions, each once.
  json nested = json::object();
  std::vector<const TypeNode*> todo{top};
  std::set<const TypeNode*> seen{top};
  while (!todo.empty()) {
    const TypeNode* n = todo.back();
    todo.pop_back();
    std::vector<const TypeNode*> next;
    for (const auto& m : n->members) next.push_back(m.type);
    next.push_back(n->base);
    next.push_back(n->element);
    for (const TypeNode* c : next) {
      while (c != nullptr && (c->kind == TypeNode::Kind::kSequence || c->kind == TypeNode::Kind::kArray)) c = c->element;
      if (c == nullptr || !seen.insert(c).second) continue;
      if (c->kind == TypeNode::Kind::kStruct || c->kind == TypeNode::Kind::kUnion) nested[c->name] = describe(*c);
      todo.push_back(c);
    }
  }
  j["nested"] = std::move(nested);
  out << j.dump(2) << "\n";
  return 0;
}

const char* instance_state(dds_instance_state_t s) {
  switch (s) {
    case DDS_IST_ALIVE: return "alive";
    case DDS_IST_NOT_ALIVE_DISPOSED: return "disposed";
    case DDS_IST_NOT_ALIVE_NO_WRITERS: return "no_writers";
  }
  return "?";
}

int run_echo(const Options& o, std::ostream& out, std::ostream& err) {
  const TopicProbe probe(o);
  if (!probe.found(err)) return kExitNotFound;
  const Session& s = probe.session();
  const dl::EndpointInfo* typed = &probe.typed();
  Descriptor desc;
  if (const int rc = build_descriptor(s, *typed, o, desc, err); rc != 0) return rc;
  TypeTree tree(s.participant().get(), DDS_SECS(5));
  const TypeNode* top = tree.resolve_top(typed->type_info);
  if (top == nullptr) {
    err << "mao-spy: member names of " << typed->type << " unavailable (" << tree.error()
        << "); members are named by position (m0, m1, ...)\n";
  }
  const dds_entity_t topic = dds_create_topic(s.participant().get(), desc.d, o.topic.c_str(), nullptr, nullptr);
  if (topic < 0) {
    err << "mao-spy: creating topic '" << o.topic << "': " << dds_strretcode(topic) << "\n";
    return kExitDds;
  }
  const dl::Entity topic_entity(topic);
  const auto qos = to_qos(reader_qos_for(probe.writers()));
  dds_entity_t reader = dds_create_reader(s.participant().get(), topic, qos.get(), nullptr);
  if (reader < 0) {
    err << "mao-spy: creating a reader of '" << o.topic << "': " << dds_strretcode(reader) << "\n";
    return kExitDds;
  }
  const dl::Entity reader_entity(reader);
  std::map<dds_instance_handle_t, std::string> writer_guids;
  auto writer_of = [&](dds_instance_handle_t h) -> const std::string& {
    auto it = writer_guids.find(h);
    if (it != writer_guids.end()) return it->second;
    std::string guid;
    if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, h); ep != nullptr) {
      guid = dl::guid_text(ep->key);
      dds_builtintopic_free_endpoint(ep);
    }
    return writer_guids[h] = guid;
  };

  const auto start = Clock::now();
  long printed = 0;
  constexpr int kBatch = 64;
  void* samples[kBatch];
  dds_sample_info_t infos[kBatch];
  while (!g_stop && (o.count == 0 || printed < o.count)) {
    if (o.duration_s > 0 && Clock::now() - start >= std::chrono::duration<double>(o.duration_s)) break;
    std::fill(std::begin(samples), std::end(samples), nullptr);
    const int n = dds_take(reader, samples, infos, kBatch, kBatch);
    if (n < 0) {
      err << "mao-spy: taking samples: " << dds_strretcode(n) << "\n";
      return kExitDds;
    }
    if (n == 0) {
      sleep_s(0.005);
      continue;
    }
    for (int i = 0; i < n && (o.count == 0 || printed < o.count); ++i) {
      const auto& info = infos[i];
      json line;
      line["topic"] = o.topic;
      line["type"] = typed->type;
      line["source_timestamp_ns"] = info.source_timestamp;
      line["writer"] = writer_of(info.publication_handle);
      line["instance_state"] = instance_state(info.instance_state);
      if (info.valid_data) {
        try {
          line["value"] = sample_to_json(desc.d->m_ops, samples[i], top);
        } catch (const UnsupportedOps& e) {
          dds_return_loan(reader, samples, n);
          err << "mao-spy: cannot decode " << typed->type << ": " << e.what() << "\n";
          return kExitType;
        }
      } else {
        line["value"] = nullptr;
      }
      out << line.dump() << "\n";
      ++printed;
    }
    out.flush();
    dds_return_loan(reader, samples, n);
  }
  return 0;
}

int run_list(const Options& o, std::ostream& out) {
  Session s(o);
  sleep_s(o.wait_s);
  const dl::Discovery d = s.builtin().snapshot();
  const json l = listing(d, o.include_self);
  if (o.as_json) {
    out << l.dump(2) << "\n";
  } else {
    print_listing(l, out);
  }
  return 0;
}

}  // namespace

int run_spy(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  Options o;
  CLI::App app{"mao-spy: participants, topics, QoS and samples of any DDS application on a domain"};
  cli::number_option(app, "--domain", o.domain, "DDS domain id", {.min = 0, .max = cli::kMaxDomainId})->capture_default_str();
  app.add_option("--dds-config", o.dds_config, "Cyclone DDS configuration file (else CYCLONEDDS_URI, else loopback)")
      ->check(CLI::ExistingFile);
  cli::number_option(app, "--wait", o.wait_s, "wait this long for discovery",
                     {.min = 1e-3, .max = cli::kMaxPeriodSeconds, .unit = "s"})
      ->capture_default_str();
  app.require_subcommand(1);
  auto* list = app.add_subcommand("list", "participants, topics, types, writers and readers with QoS and matches");
  list->add_flag("--json", o.as_json, "JSON instead of the table");
  list->add_flag("--self", o.include_self, "also list mao-spy's own participant");
  auto* echo = app.add_subcommand("echo", "print the samples of TOPIC as JSON lines");
  echo->add_option("topic", o.topic, "topic name")->required();
  cli::number_option(*echo, "--count", o.count, "stop after this many samples",
                     {.min = 1, .max = 1e12, .zero = "no limit"});
  cli::number_option(*echo, "--duration", o.duration_s, "stop after this long",
                     {.min = 1e-3, .max = cli::kMaxSeconds, .unit = "s", .zero = "until SIGINT"});
  auto* type = app.add_subcommand("type", "print the discovered type of TOPIC");
  type->add_option("topic", o.topic, "topic name")->required();
  for (auto* sub : {list, echo, type}) sub->fallthrough();  // --domain, --wait after the verb too
  if (auto rc = cli::parse_or_exit(app, argc, argv, "mao-spy", out, err)) return *rc;

  g_stop = false;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  try {
    if (list->parsed()) return run_list(o, out);
    if (echo->parsed()) return run_echo(o, out, err);
    return run_type(o, out, err);
  } catch (const dl::DdsError& e) {
    err << "mao-spy: " << e.what() << "\n";
    return kExitDds;
  } catch (const std::runtime_error& e) {
    err << "mao-spy: " << e.what() << "\n";
    return kExitDds;
  }
}

}  // namespace mao::spy
