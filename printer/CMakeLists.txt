# splitprint::printer: printer profile, G-code link and transports, simulated printer, slicer adapter.
set(PRINTER_LINK_SOURCES src/errors.cpp src/gcode_line.cpp src/response.cpp src/transport.cpp src/link.cpp src/job.cpp)
set(PRINTER_SIM_SOURCES src/sim_printer.cpp src/sim_faults.cpp src/sim_heater.cpp src/sim_pty.cpp)
set(PRINTER_PREPARE_SOURCES src/profile.cpp src/toolpath.cpp src/slicer.cpp src/bed_layout.cpp src/prepare_job.cpp)

if(PRINTER_LINK_SOURCES OR PRINTER_SIM_SOURCES OR PRINTER_PREPARE_SOURCES)
  add_library(splitprint_printer STATIC ${PRINTER_LINK_SOURCES} ${PRINTER_SIM_SOURCES} ${PRINTER_PREPARE_SOURCES})
  target_include_directories(splitprint_printer PUBLIC include PRIVATE src)
  target_link_libraries(splitprint_printer PUBLIC Boost::headers
    PRIVATE PkgConfig::SERIALPORT Threads::Threads splitprint_warnings)
  target_link_libraries(splitprint_printer PUBLIC splitprint::core PRIVATE nlohmann_json::nlohmann_json)  # prepare
else()
  add_library(splitprint_printer INTERFACE)
endif()
add_library(splitprint::printer ALIAS splitprint_printer)
