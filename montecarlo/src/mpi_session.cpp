#include "cmkf/montecarlo/mpi_session.hpp"

#include <mpi.h>

#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace cmkf::mc {

namespace {

constexpr int kTagSize = 1;
constexpr int kTagData = 2;
// MPI counts are ints: large blobs go in pieces.
constexpr std::size_t kPiece = std::size_t{1} << 30;

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw std::runtime_error(std::string("MPI error in ") + what);
}

class MpiTransport final : public Transport {
 public:
  MpiTransport() {
    check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }

  std::string broadcast(const std::string& value) override {
    std::uint64_t n = value.size();
    check(MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "MPI_Bcast");
    std::string out = rank_ == 0 ? value : std::string(n, '\0');
    for (std::size_t off = 0; off < n; off += kPiece) {
      const auto len = static_cast<int>(std::min<std::size_t>(kPiece, n - off));
      check(MPI_Bcast(out.data() + off, len, MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
    }
    return out;
  }

  void send_to_root(const std::string& blob) override {
    std::uint64_t n = blob.size();
    check(MPI_Send(&n, 1, MPI_UINT64_T, 0, kTagSize, MPI_COMM_WORLD), "MPI_Send");
    for (std::size_t off = 0; off < n; off += kPiece) {
      const auto len = static_cast<int>(std::min<std::size_t>(kPiece, n - off));
      check(MPI_Send(blob.data() + off, len, MPI_CHAR, 0, kTagData, MPI_COMM_WORLD), "MPI_Send");
    }
  }

  std::string receive() override {
    std::uint64_t n = 0;
    MPI_Status st;
    check(MPI_Recv(&n, 1, MPI_UINT64_T, MPI_ANY_SOURCE, kTagSize, MPI_COMM_WORLD, &st), "MPI_Recv");
    // Messages from one sender arrive in order: the pieces follow from the same source.
    std::string out(n, '\0');
    for (std::size_t off = 0; off < n; off += kPiece) {
      const auto len = static_cast<int>(std::min<std::size_t>(kPiece, n - off));
      check(MPI_Recv(out.data() + off, len, MPI_CHAR, st.MPI_SOURCE, kTagData, MPI_COMM_WORLD,
                     MPI_STATUS_IGNORE),
            "MPI_Recv");
    }
    return out;
  }

  bool all_ok(bool ok) override {
    int in = ok ? 1 : 0, out = 0;
    check(MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LAND, MPI_COMM_WORLD), "MPI_Allreduce");
    return out != 0;
  }

 private:
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = 0;
  check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  transport_ = std::make_unique<MpiTransport>();
}

MpiSession::~MpiSession() {
  transport_.reset();
  MPI_Finalize();
}

Transport& MpiSession::transport() { return *transport_; }

void MpiSession::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::abort();
}

}  // namespace cmkf::mc
