# mao_report: CSV output of runs and their figures (gnuplot).
add_library(mao_report
  csv_file.cpp
  csv_writer.cpp
  fault_figure.cpp
  gnuplot.cpp
  run_figure.cpp
)
target_include_directories(mao_report PUBLIC ${PROJECT_SOURCE_DIR}/common)
target_link_libraries(mao_report PUBLIC mao_sim)
