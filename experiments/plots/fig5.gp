# Fig. 5: SINR with and without the AIRS; AIRS gain vs N_A under blockage.
# Usage: gnuplot -e "outdir='results'" fig5.gp
set terminal pngcairo size 1300,550 enhanced font "DejaVu Sans,11"
set output outdir.'/fig5.png'
set datafile separator ','
set multiplot layout 1,2
set grid
labels = outdir.'/fig5_labels.txt'
n = int(system('wc -l < '.labels))
label(i) = system(sprintf("sed -n %dp '%s'", i, labels))
set key left top
set logscale y
set xlabel 'transmit power per UE (dBW)'
set ylabel 'mean SINR (linear)'
set title '(a) SINR vs power under DISCO jamming'
plot for [i=1:n] outdir.'/fig5_sinr_vs_power.csv' every ::1 using 1:(column(2*i)):(column(2*i+1)) \
       with yerrorlines lw 2 title label(i)
unset logscale y
set logscale x 2
set key left top
set xlabel 'AIRS elements N_A'
set ylabel 'SINR gain over no AIRS (%)'
set title '(b) AIRS gain vs size, with blockage B of the UE-side links'
stats outdir.'/fig5_airs_gain.csv' every ::1 using 1 nooutput
ncol = STATS_columns
hdr = system("head -1 '".outdir."/fig5_airs_gain.csv'")
bl(i) = system(sprintf("head -1 '%s/fig5_airs_gain.csv' | cut -d, -f%d | sed 's/gain_pct_block//; s/_mean//'", outdir, 2*i))
plot for [i=1:(ncol-1)/2] outdir.'/fig5_airs_gain.csv' every ::1 using 1:(column(2*i)):(column(2*i+1)) \
       with yerrorlines lw 2 title 'B = '.bl(i).' dB'
unset multiplot
