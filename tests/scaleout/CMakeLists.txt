# Scale-out tests: ping and the agent check, `shadepipe client` resending after a service
# dies, HAProxy in front of three services with one killed and one stopped mid-run,
# `grade --connect` through HAProxy, and the GNU parallel recipe (deploy/haproxy/). Label
# scaleout only: they start several services and HAProxy, so the sanitizer build's
# protocol and stability tiers leave them out. The HAProxy and parallel tests skip with a
# message where Debian's haproxy or parallel is not installed (scripts/install-deps.sh
# installs both).
add_test(NAME scaleout
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(scaleout PROPERTIES
  LABELS scaleout
  TIMEOUT 300
  ENVIRONMENT "SHADEPIPE_BIN=$<TARGET_FILE:shadepipe>")
