# common/: what is not a block and not a diagram -- a small pool of long-lived worker threads.
spinner_library(NAME spinner_common SOURCES worker_pool.cc DEPS Threads::Threads)
