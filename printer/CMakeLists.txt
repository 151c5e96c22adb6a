# splitprint::printer: printer profile, G-code link and transports, simulated printer, slicer adapter.
set(PRINTER_LINK_SOURCES)
set(PRINTER_SIM_SOURCES)
set(PRINTER_PREPARE_SOURCES)

if(PRINTER_LINK_SOURCES OR PRINTER_SIM_SOURCES OR PRINTER_PREPARE_SOURCES)
  add_library(splitprint_printer ${PRINTER_LINK_SOURCES} ${PRINTER_SIM_SOURCES} ${PRINTER_PREPARE_SOURCES})
else()
  add_library(splitprint_printer INTERFACE)
endif()
add_library(splitprint::printer ALIAS splitprint_printer)
