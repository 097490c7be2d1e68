# The external grader image for PrairieLearn: Debian 12 with shadepipe built from this
# repository and run.sh as /usr/local/bin/shadepipe-grade-pl (README.md beside this file).
# Build from the repository's root:
#   docker build -f examples/grading/prairielearn/Dockerfile -t COURSE/shadepipe-grader .
FROM debian:12-slim
COPY . /opt/shadepipe-src
RUN SHADEPIPE_SOURCE=/opt/shadepipe-src SHADEPIPE_BUILD=/tmp/shadepipe-build \
      bash /opt/shadepipe-src/examples/grading/gradescope/setup.sh \
 && install -m 755 /opt/shadepipe-src/examples/grading/prairielearn/run.sh /usr/local/bin/shadepipe-grade-pl \
 && rm -rf /tmp/shadepipe-build /opt/shadepipe-src /var/lib/apt/lists/*
