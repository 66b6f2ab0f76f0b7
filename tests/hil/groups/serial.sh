# SPDX-License-Identifier: MIT
# Guest side of the serial group (runs inside the guest, from run-group):
# the wand link arrives on /dev/ttyS1, the UART QEMU wires to the host peer.
#   serial.sh <probe> <results-dir>
probe=$1 res=$2
export WANDREC_HIL_RESULTS=$res WANDREC_HIL_SERIAL_PORT=/dev/ttyS1
[ -e /sys/class/tty/ttyS1 ] || { echo "no ttyS1 in the guest"; exit 1; }
echo "ttyS1: $(cat /sys/class/tty/ttyS1/type 2>/dev/null) port $(cat /sys/class/tty/ttyS1/port) irq $(cat /sys/class/tty/ttyS1/irq)"
"$probe" --gtest_color=no --gtest_output="xml:$res/results.xml"
echo "probe exit $?"
[ -s "$res/results.xml" ]
