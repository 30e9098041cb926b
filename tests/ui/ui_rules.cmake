# The module rules of ui/ (issue 8): no device, no thread, no Bullet, no robot link. Run by ctest
# as `cmake -DUI_DIR=... -DUI_LIBS=... -P ui_rules.cmake`: greps every ui/ source for what
# opens a device or starts a thread, and checks armlab_ui's link libraries.
file(GLOB sources ${UI_DIR}/*.h ${UI_DIR}/*.cpp)
if(NOT sources)
  message(FATAL_ERROR "no sources under ${UI_DIR}")
endif()
set(forbidden
  "#include <thread>" "#include <future>" "#include <pthread.h>" "#include <termios.h>"
  "#include <fcntl.h>" "#include <asm/termbits.h>" "#include <sys/ioctl.h>"
  "std::thread" "std::jthread" "std::async" "pthread_create" "posix_openpt" "::open(" "tcsetattr"
  "#include \"engine/link/" "#include \"engine/plant/" "#include \"app/lab/" "#include <Bullet"
  "#include <btBullet" "btMultiBody")
set(failures "")
foreach(f ${sources})
  file(READ ${f} text)
  foreach(word ${forbidden})
    string(FIND "${text}" "${word}" at)
    if(at GREATER -1)
      list(APPEND failures "${f}: contains `${word}`")
    endif()
  endforeach()
endforeach()
# armlab_ui's own link libraries: ImGui, GL, the model; never a device, Bullet or the session.
foreach(lib armlab_link armlab_plant armlab_lab armlab_control armlab_rt BULLET Threads)
  string(FIND "${UI_LIBS}" "${lib}" at)
  if(at GREATER -1)
    list(APPEND failures "armlab_ui links ${lib} (${UI_LIBS})")
  endif()
endforeach()
list(LENGTH sources n)
if(failures)
  string(REPLACE ";" "\n  " text "${failures}")
  message(FATAL_ERROR "ui/ breaks its rules:\n  ${text}")
endif()
message(STATUS "ui/: ${n} files without devices, threads, Bullet or the link; links: ${UI_LIBS}")
