# SPDX-License-Identifier: MIT
# Guest side of the vivid group (runs inside the guest, from run-group):
# one vivid instance with an HDMI capture input and an HDMI video output.
# ccs_cap_mode=0: no crop, compose or scaler on capture, so like a camera
# it delivers only its source size (1280x720) and adjusts any other.
#   vivid.sh <probe> <results-dir>
probe=$1 res=$2
modprobe vivid n_devs=1 node_types=0x101 num_inputs=1 input_types=0x3 num_outputs=1 output_types=0x1 ccs_cap_mode=0 ||
  { echo "modprobe vivid failed"; exit 1; }
for d in /sys/class/video4linux/video*; do
  case $(cat "$d/name") in
    *vid-cap) export WANDREC_HIL_VIVID_CAPTURE=/dev/${d##*/} ;;
    *vid-out) export WANDREC_HIL_VIVID_OUTPUT=/dev/${d##*/} ;;
  esac
done
echo "vivid: capture $WANDREC_HIL_VIVID_CAPTURE, output $WANDREC_HIL_VIVID_OUTPUT"
export WANDREC_HIL_RESULTS=$res
"$probe" --gtest_color=no --gtest_output="xml:$res/results.xml"
echo "probe exit $?"
[ -s "$res/results.xml" ]
