# Fig. 4: SINR vs transmit power under active and DISCO jamming.
# Usage: gnuplot -e "outdir='results'" fig4.gp
set terminal pngcairo size 900,600 enhanced font "DejaVu Sans,11"
set output outdir.'/fig4.png'
set datafile separator ','
set key outside right top
set grid
set logscale y
set xlabel 'transmit power per UE (W)'
set ylabel 'mean SINR (linear)'
set title 'SINR vs transmit power: active jammer vs DIRS (no AIRS)'
labels = outdir.'/fig4_labels.txt'
n = int(system('wc -l < '.labels))
label(i) = system(sprintf("sed -n %dp '%s'", i, labels))
# The last label is the DIRS saturation limit (last two CSV columns).
plot for [i=1:n-1] outdir.'/fig4_sinr_vs_power.csv' every ::1 using 1:(column(2*i)):(column(2*i+1)) \
       with yerrorlines lw 2 title label(i), \
     outdir.'/fig4_sinr_vs_power.csv' every ::1 using 1:(column(2*n)) with lines dt 2 lw 2 lc rgb 'black' title label(n)
