# SPDX-License-Identifier: MIT
# Guest side of the gpio group (runs inside the guest, from run-group): one
# gpio-sim chip (out-of-tree module) with named lines: record and mark
# (button inputs, driven from outside through sysfs `pull`) and led (output);
# vivid as the camera of the wandrecd check.
#   gpio.sh <probe> <results-dir>
probe=$1 res=$2
modprobe configfs && mount -t configfs configfs /sys/kernel/config || { echo "configfs unavailable"; exit 1; }
modprobe gpio-sim || { echo "modprobe gpio-sim failed"; exit 1; }
C=/sys/kernel/config/gpio-sim/hil
mkdir $C $C/bank0
echo 4 > $C/bank0/num_lines
echo hil-bank0 > $C/bank0/label
i=0; for n in record led mark; do mkdir $C/bank0/line$i; echo $n > $C/bank0/line$i/name; i=$((i + 1)); done
echo 1 > $C/live || { echo "gpio-sim chip did not go live"; exit 1; }
CHIP=$(cat $C/bank0/chip_name)
export WANDREC_HIL_GPIO_CHIP=$CHIP WANDREC_HIL_GPIO_SYSFS=/sys/devices/platform/$(cat $C/dev_name)/$CHIP
echo "gpio-sim: $CHIP at $WANDREC_HIL_GPIO_SYSFS"
# a camera for the wandrecd check: vivid's webcam input
modprobe vivid n_devs=1 node_types=0x1 num_inputs=1 input_types=0x0
for d in /sys/class/video4linux/video*; do
  [ -e "$d" ] || continue
  case $(cat "$d/name") in *vid-cap) export WANDREC_HIL_VIVID_CAPTURE=/dev/${d##*/} ;; esac
done
export WANDREC_HIL_RESULTS=$res
"$probe" --gtest_color=no --gtest_output="xml:$res/results.xml"
echo "probe exit $?"
[ -s "$res/results.xml" ]
