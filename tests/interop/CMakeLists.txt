# Interop tests (`hepaflow convert`, docs/interop.md).
hepaflow_add_test(test_interop_openbf SOURCES test_openbf.cpp LINKS hepaflow_interop LABELS interop)
hepaflow_add_test(test_interop_simvascular SOURCES test_simvascular.cpp
                  LINKS hepaflow_interop VTK::CommonDataModel LABELS interop)
hepaflow_add_test(test_interop_formats SOURCES test_formats.cpp LINKS hepaflow_interop LABELS interop)
hepaflow_add_test(test_interop_published SOURCES test_published.cpp LINKS hepaflow_interop LABELS interop)
