<?xml version="1.0" ?>
<System openmmVersion="8.6.1" type="System" version="1">
	<PeriodicBoxVectors>
		<A x="2" y="0" z="0"/>
		<B x="0" y="2" z="0"/>
		<C x="0" y="0" z="2"/>
	</PeriodicBoxVectors>
	<Particles>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
		<Particle mass="39.948"/>
	</Particles>
	<Constraints/>
	<Forces>
		<Force energy="-0.5*k_fene*r0^2*log(1 - (r/r0)^2)" forceGroup="0" name="CustomBondForce" type="CustomBondForce" usesPeriodic="0" version="3">
			<PerBondParameters/>
			<GlobalParameters>
				<Parameter default="258.9290657439446" name="k_fene"/>
				<Parameter default=".51" name="r0"/>
			</GlobalParameters>
			<EnergyParameterDerivatives/>
			<Bonds>
				<Bond p1="0" p2="1"/>
				<Bond p1="1" p2="2"/>
				<Bond p1="2" p2="3"/>
				<Bond p1="3" p2="4"/>
				<Bond p1="4" p2="5"/>
				<Bond p1="5" p2="6"/>
				<Bond p1="6" p2="7"/>
				<Bond p1="7" p2="8"/>
				<Bond p1="8" p2="9"/>
			</Bonds>
		</Force>
		<Force cutoff=".38163709642518684" energy="4*eps_wca*((sig_wca/r)^12 - (sig_wca/r)^6) + eps_wca" forceGroup="0" method="1" name="CustomNonbondedForce" switchingDistance="-1" type="CustomNonbondedForce" useLongRangeCorrection="0" useSwitchingFunction="0" version="3">
			<PerParticleParameters/>
			<GlobalParameters>
				<Parameter default=".34" name="sig_wca"/>
				<Parameter default=".99774" name="eps_wca"/>
			</GlobalParameters>
			<ComputedValues/>
			<EnergyParameterDerivatives/>
			<Particles>
				<Particle/>
				<Particle/>
				<Particle/>
				<Particle/>
				<Particle/>
				<Particle/>
				<Particle/>
				<Particle/>
				<Particle/>
				<Particle/>
			</Particles>
			<Exclusions/>
			<Functions/>
			<InteractionGroups/>
		</Force>
	</Forces>
</System>
