#include "tools/sweep/mpi_links.h"

#include <cstdlib>
#include <string>

#include <mpi.h>

namespace spinner::tools {
namespace {

constexpr int kRequest = 1;
constexpr int kAssign = 2;

}  // namespace

bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

MpiSession::MpiSession(int* argc, char*** argv) {
  MPI_Init(argc, argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() { MPI_Finalize(); }

void MpiSession::Abort(int status) {
  MPI_Abort(MPI_COMM_WORLD, status);
  std::exit(status);
}

bool MpiWorkerLink::Poll(int* rank, std::optional<study::sweep::CaseOutcome>* finished) {
  int flag = 0;
  MPI_Status status;
  MPI_Iprobe(MPI_ANY_SOURCE, kRequest, MPI_COMM_WORLD, &flag, &status);
  if (!flag) return false;
  int count = 0;
  MPI_Get_count(&status, MPI_CHAR, &count);
  std::string text(static_cast<std::size_t>(count), '\0');
  MPI_Recv(text.data(), count, MPI_CHAR, status.MPI_SOURCE, kRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  *rank = status.MPI_SOURCE;
  if (text.empty()) {
    finished->reset();
  } else {
    *finished = study::sweep::CaseOutcome::FromJson(text, "rank " + std::to_string(*rank) + "'s report");
  }
  return true;
}

void MpiWorkerLink::Assign(int rank, int index) {
  MPI_Send(&index, 1, MPI_INT, rank, kAssign, MPI_COMM_WORLD);
}

int MpiCoordinatorLink::Next(const std::optional<study::sweep::CaseOutcome>& finished) {
  const std::string text = finished ? finished->ToJson() : std::string();
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, 0, kRequest, MPI_COMM_WORLD);
  int index = -1;
  MPI_Recv(&index, 1, MPI_INT, 0, kAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return index;
}

}  // namespace spinner::tools
