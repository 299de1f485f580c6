# The operator and monitoring tools (maoctl, mao-monitor, mao-record) against
# a fake component and synthetic samples, over loopback-only DDS.
# Included from tests/CMakeLists.txt (needs mao_add_test and the tools'
# folders tools/maoctl, tools/mao_monitor, tools/mao_record).
mao_add_test(tools_dds_test LABEL integration
  SOURCES unit/tools_dds_test.cpp
  LIBS maoctl_tool mao_monitor_tool mao_record_tool)
