# SPDX-License-Identifier: MIT
# Guest side of the libcamera group (runs inside the guest, from run-group):
# vimc (out-of-tree module) as the camera; libcamera's vimc pipeline needs
# the IPA modules (libcamera-ipa, in the guest layer) and, as the guest runs
# no udevd, a placeholder udev database entry per media/video node (libudev
# ignores devices without one).
#   libcamera.sh <probe> <results-dir>
probe=$1 res=$2
modprobe vimc || { echo "modprobe vimc failed"; exit 1; }
for i in $(seq 50); do ls /sys/bus/media/devices/media* >/dev/null 2>&1 && break; sleep 0.1; done
mkdir -p /run/udev/data
for d in /sys/bus/media/devices/* /sys/class/video4linux/*; do echo I:1 > /run/udev/data/c$(cat $d/dev); done
ls /usr/lib/x86_64-linux-gnu/libcamera/ipa_vimc.so >/dev/null || { echo "libcamera-ipa missing in the guest"; exit 1; }
export WANDREC_HIL_RESULTS=$res WANDREC_HIL_VIMC=1 LIBCAMERA_LOG_LEVELS=*:WARN
"$probe" --gtest_color=no --gtest_output="xml:$res/results.xml"
echo "probe exit $?"
[ -s "$res/results.xml" ]
