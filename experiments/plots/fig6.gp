# Fig. 6: utility heat maps over AIRS positions, one row per blockage.
# Usage: gnuplot -e "outdir='results'" fig6.gp
blist = outdir.'/fig6_blockages.txt'
nb = int(system('wc -l < '.blist))
bval(i) = system(sprintf("sed -n %dp '%s'", i, blist))
set terminal pngcairo size 1200,(430*nb) enhanced font "DejaVu Sans,11"
set output outdir.'/fig6.png'
set datafile separator ','
set multiplot layout nb,2
set palette rgbformulae 33,13,10
set cblabel 'sum utility (bit/J)'
set format cb '%.3s%c'
set size ratio -1
do for [i=1:nb] {
  set xlabel 'x_A (m)'; set ylabel 'y_A (m)'
  set title sprintf('(x, y) plane, blockage %s dB', bval(i))
  plot outdir.'/fig6_xy_block'.bval(i).'.csv' every ::1 using 1:2:3 with image notitle
  set xlabel 'y_A (m)'; set ylabel 'z_A (m)'
  set title sprintf('(y, z) plane, blockage %s dB', bval(i))
  plot outdir.'/fig6_yz_block'.bval(i).'.csv' every ::1 using 1:2:3 with image notitle
}
unset multiplot
